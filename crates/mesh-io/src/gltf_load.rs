//! glTF 2.0 (`.gltf` with external or embedded buffers, `.glb`), through the `gltf` crate.

use crate::text;
use geometry::{MeshError, TriMesh};
use glam::{DMat4, DQuat, DVec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use std::path::Path;

/// Parses a glTF document (see [`crate::load`]): the document and its buffers, the meshes
/// placed by the node hierarchy, then every triangle primitive of each, welded.
pub(crate) fn parse(path: &Path, bytes: &[u8]) -> Result<TriMesh, MeshError> {
    let (document, buffers) = open(path, bytes)?;
    let placed = placed_meshes(path, &document)?;
    let mut out = Soup::default();
    for (mi, m) in placed {
        let Some(mesh) = document.meshes().nth(mi) else {
            continue;
        };
        for prim in mesh.primitives() {
            out.add_primitive(path, &prim, mi, m, &buffers)?;
        }
    }
    let Soup {
        vertices,
        triangles,
    } = out;
    if vertices.len() > u32::MAX as usize {
        return Err(MeshError::Unsupported {
            path: path.to_path_buf(),
            what: format!("{} vertices (at most 2^32 - 1)", vertices.len()),
        });
    }
    Ok(weld(TriMesh {
        vertices,
        triangles,
    }))
}

/// The error about `element` of the document `path`.
pub(crate) fn invalid(path: &Path, element: &str, message: String) -> MeshError {
    MeshError::Invalid {
        path: path.to_path_buf(),
        element: element.to_string(),
        message,
    }
}

/// The `gltf` crate's error as ours: a JSON error names its line.
fn gltf_error(path: &Path, e: gltf::Error) -> MeshError {
    match e {
        gltf::Error::Deserialize(j) => MeshError::Parse {
            path: path.to_path_buf(),
            line: j.line().max(1),
            message: format!("invalid glTF JSON: {j}"),
        },
        gltf::Error::Binary(b) => invalid(path, "GLB container", b.to_string()),
        e => invalid(path, "document", e.to_string()),
    }
}

/// The validated document and its buffers' data (external files next to `path`).
pub(crate) fn open(
    path: &Path,
    bytes: &[u8],
) -> Result<(gltf::Document, Vec<gltf::buffer::Data>), MeshError> {
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| gltf_error(path, e))?;
    // gltf-json 1.4's validation indexes the accessors by POSITION unchecked (it panics on an
    // index out of range): check the attributes' indices before validating.
    let json = document.into_json();
    check_attribute_indices(path, &json)?;
    let document = gltf::Document::from_json(json).map_err(|e| gltf_error(path, e))?;
    let buffers = gltf::import_buffers(&document, path.parent(), blob).map_err(|e| {
        let uris: Vec<String> = document
            .buffers()
            .map(|b| match b.source() {
                gltf::buffer::Source::Bin => format!("buffer {}: GLB chunk", b.index()),
                gltf::buffer::Source::Uri(u) if u.starts_with("data:") => {
                    format!("buffer {}: data URI", b.index())
                }
                gltf::buffer::Source::Uri(u) => format!("buffer {}: '{u}'", b.index()),
            })
            .collect();
        invalid(
            path,
            "buffers",
            format!("cannot load the buffer data: {e} ({})", uris.join(", ")),
        )
    })?;
    Ok((document, buffers))
}

/// Every attribute of every primitive names an accessor that exists.
fn check_attribute_indices(path: &Path, json: &gltf::json::Root) -> Result<(), MeshError> {
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(a) = prim
                .attributes
                .values()
                .find(|a| a.value() >= json.accessors.len())
            {
                return Err(invalid(
                    path,
                    &format!("mesh {m}, primitive {p}"),
                    format!(
                        "attribute accessor {} of {}",
                        a.value(),
                        json.accessors.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The meshes to place, with their world transforms: those of the default scene (else the
/// first scene, else every root node) depth first; every mesh untransformed when there are no
/// nodes.
fn placed_meshes(path: &Path, document: &gltf::Document) -> Result<Vec<(usize, DMat4)>, MeshError> {
    let node_count = document.nodes().len();
    if node_count == 0 {
        return Ok(document
            .meshes()
            .map(|m| (m.index(), DMat4::IDENTITY))
            .collect());
    }
    let roots: Vec<gltf::Node<'_>> = match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(scene) => scene.nodes().collect(),
        None => {
            let mut is_child = vec![false; node_count];
            for n in document.nodes() {
                for c in n.children() {
                    is_child[c.index()] = true;
                }
            }
            document.nodes().filter(|n| !is_child[n.index()]).collect()
        }
    };
    let mut placed: Vec<(usize, DMat4)> = Vec::new();
    let mut stack: Vec<(gltf::Node<'_>, DMat4)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, DMat4::IDENTITY))
        .collect();
    let mut visits = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visits += 1;
        if visits > node_count {
            return Err(invalid(
                path,
                &format!("node {}", node.index()),
                "the node hierarchy has a cycle or a shared child".to_string(),
            ));
        }
        let m = parent * node_matrix(&node);
        if let Some(mesh) = node.mesh() {
            placed.push((mesh.index(), m));
        }
        let children: Vec<_> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, m)));
    }
    Ok(placed)
}

/// The triangles read so far, over the vertices of every primitive (not yet welded).
#[derive(Default)]
pub(crate) struct Soup {
    pub(crate) vertices: Vec<DVec3>,
    pub(crate) triangles: Vec<[u32; 3]>,
}

impl Soup {
    /// Adds the triangles of primitive `prim` of mesh `mi` placed by `m` (points and lines
    /// bound no volume: skipped).
    fn add_primitive(
        &mut self,
        path: &Path,
        prim: &gltf::Primitive<'_>,
        mi: usize,
        m: DMat4,
        buffers: &[gltf::buffer::Data],
    ) -> Result<(), MeshError> {
        let element = format!("mesh {mi} primitive {}", prim.index());
        let bad = |message: String| invalid(path, &element, message);
        let mode = prim.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            return Ok(());
        }
        let positions = read_positions(prim, buffers).map_err(bad)?;
        let indices = read_indices(prim, buffers, positions.len()).map_err(bad)?;
        let base = self.vertices.len();
        for (k, p) in positions.iter().enumerate() {
            let p = m.transform_point3(DVec3::new(
                f64::from(p[0]),
                f64::from(p[1]),
                f64::from(p[2]),
            ));
            let p = text::point(p.x, p.y, p.z)
                .map_err(|msg| invalid(path, &format!("{element} vertex {k}"), msg))?;
            self.vertices.push(p);
        }
        let n = positions.len();
        if let Some(&i) = indices.iter().find(|&&i| i as usize >= n) {
            return Err(bad(format!(
                "index {i} is out of range: the primitive has {n} vertices"
            )));
        }
        self.add_triangles(mode, &indices, base, m.determinant() < 0.0)
            .map_err(bad)
    }

    /// The triangles of `indices` (into the vertices from `base`) in `mode`, their corners
    /// reversed under a `mirror`ing transform.
    pub(crate) fn add_triangles(
        &mut self,
        mode: Mode,
        indices: &[u32],
        base: usize,
        mirror: bool,
    ) -> Result<(), String> {
        let triangles = &mut self.triangles;
        let mut tri = |a: u32, b: u32, c: u32| {
            let t = [a, b, c].map(|i| (base + i as usize) as u32);
            triangles.push(if mirror { [t[0], t[2], t[1]] } else { t });
        };
        match mode {
            Mode::Triangles => {
                if indices.len() % 3 != 0 {
                    return Err(format!(
                        "{} indices: not a multiple of 3 for triangles",
                        indices.len()
                    ));
                }
                for c in indices.chunks_exact(3) {
                    tri(c[0], c[1], c[2]);
                }
            }
            Mode::TriangleStrip => {
                for k in 0..indices.len().saturating_sub(2) {
                    let (a, b, c) = (indices[k], indices[k + 1], indices[k + 2]);
                    if k % 2 == 0 {
                        tri(a, b, c);
                    } else {
                        tri(b, a, c);
                    }
                }
            }
            _ => {
                for k in 1..indices.len().saturating_sub(1) {
                    tri(indices[0], indices[k], indices[k + 1]);
                }
            }
        }
        Ok(())
    }
}

/// The positions of a primitive, all in its buffer.
pub(crate) fn read_positions(
    prim: &gltf::Primitive<'_>,
    buffers: &[gltf::buffer::Data],
) -> Result<Vec<[f32; 3]>, String> {
    let Some(pos) = prim.get(&gltf::Semantic::Positions) else {
        return Err("no POSITION attribute".to_string());
    };
    check_accessor(&pos, DataType::F32, Dimensions::Vec3)
        .map_err(|msg| format!("POSITION accessor: {msg}"))?;
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
    let positions: Vec<[f32; 3]> = reader
        .read_positions()
        .ok_or_else(|| "the POSITION data lies outside its buffer".to_string())?
        .collect();
    if positions.len() != pos.count() {
        return Err(format!(
            "POSITION has {} of its {} values in the buffer",
            positions.len(),
            pos.count()
        ));
    }
    Ok(positions)
}

/// The vertex indices of a primitive (`0..vertices` without an index accessor), all in its
/// buffer; not checked against `vertices`.
pub(crate) fn read_indices(
    prim: &gltf::Primitive<'_>,
    buffers: &[gltf::buffer::Data],
    vertices: usize,
) -> Result<Vec<u32>, String> {
    let Some(acc) = prim.indices() else {
        return Ok((0..vertices as u32).collect());
    };
    if !matches!(
        acc.data_type(),
        DataType::U8 | DataType::U16 | DataType::U32
    ) {
        return Err("indices must be unsigned byte, short or int".to_string());
    }
    check_accessor(&acc, acc.data_type(), Dimensions::Scalar)
        .map_err(|msg| format!("indices accessor: {msg}"))?;
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
    let idx: Vec<u32> = reader
        .read_indices()
        .ok_or_else(|| "the index data lies outside its buffer".to_string())?
        .into_u32()
        .collect();
    if idx.len() != acc.count() {
        return Err(format!(
            "indices: {} of {} values in the buffer",
            idx.len(),
            acc.count()
        ));
    }
    Ok(idx)
}

/// The node's local transform in `f64` (translation * rotation * scale).
pub(crate) fn node_matrix(node: &gltf::Node<'_>) -> DMat4 {
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => {
            DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)))
        }
        gltf::scene::Transform::Decomposed {
            translation: t,
            rotation: r,
            scale: s,
        } => {
            let q = DQuat::from_xyzw(
                f64::from(r[0]),
                f64::from(r[1]),
                f64::from(r[2]),
                f64::from(r[3]),
            );
            let q = if q.length_squared() > 0.0 {
                q.normalize()
            } else {
                DQuat::IDENTITY
            };
            DMat4::from_scale_rotation_translation(
                DVec3::from_array(s.map(f64::from)),
                q,
                DVec3::from_array(t.map(f64::from)),
            )
        }
    }
}

/// Checks what the `gltf` reader would otherwise trust: type, dimensions, a non-empty count,
/// a stride of at least one element, a non-empty sparse part.
pub(crate) fn check_accessor(
    acc: &gltf::Accessor<'_>,
    ty: DataType,
    dim: Dimensions,
) -> Result<(), String> {
    if acc.data_type() != ty || acc.dimensions() != dim {
        return Err(format!(
            "expected {ty:?} {dim:?}, found {:?} {:?}",
            acc.data_type(),
            acc.dimensions()
        ));
    }
    if acc.count() == 0 {
        return Err("no elements".to_string());
    }
    if let Some(view) = acc.view() {
        if view.stride().is_some_and(|s| s < acc.size()) {
            return Err(format!(
                "byte stride {} is smaller than an element ({} bytes)",
                view.stride().unwrap_or(0),
                acc.size()
            ));
        }
    } else if acc.sparse().is_none() {
        return Err("no buffer view".to_string());
    }
    if let Some(sp) = acc.sparse() {
        if sp.count() == 0 {
            return Err("empty sparse part".to_string());
        }
    }
    Ok(())
}

/// Merges vertices with identical positions (`-0.0 == 0.0`), keeping the first occurrences in
/// order.
pub(crate) fn weld(mesh: TriMesh) -> TriMesh {
    let key = |p: DVec3| [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
    let mut order: Vec<u32> = (0..mesh.vertices.len() as u32).collect();
    order.sort_unstable_by_key(|&i| (key(mesh.vertices[i as usize]), i));
    // representative (first index) of each vertex
    let mut rep = vec![0u32; mesh.vertices.len()];
    let mut k = 0;
    while k < order.len() {
        let first = order[k];
        let kf = key(mesh.vertices[first as usize]);
        let mut j = k;
        while j < order.len() && key(mesh.vertices[order[j] as usize]) == kf {
            rep[order[j] as usize] = first;
            j += 1;
        }
        k = j;
    }
    let mut new_index = vec![u32::MAX; mesh.vertices.len()];
    let mut vertices = Vec::new();
    for (i, &p) in mesh.vertices.iter().enumerate() {
        if rep[i] as usize == i {
            new_index[i] = vertices.len() as u32;
            vertices.push(p);
        }
    }
    let triangles = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| new_index[rep[i as usize] as usize]))
        .collect();
    TriMesh {
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fuzz crash (fuzz/crashes/gltf/): a POSITION accessor out of range made gltf-json's
    /// validation panic; it is an error naming the primitive.
    #[test]
    fn position_accessor_out_of_range_is_an_error() {
        let json = br#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":3}}]}],"accessors":[]}"#;
        let e = parse(Path::new("f.gltf"), json).unwrap_err().to_string();
        assert!(
            e.contains("mesh 0, primitive 0") && e.contains("accessor 3 of 0"),
            "{e}"
        );
    }

    #[test]
    fn weld_merges_equal_positions_in_first_occurrence_order() {
        let m = TriMesh {
            vertices: vec![
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(0.0, -0.0, 0.0),
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
            ],
            triangles: vec![[0, 1, 4], [2, 3, 4]],
        };
        let w = weld(m);
        assert_eq!(w.vertices.len(), 3);
        assert_eq!(w.vertices[0], DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(w.triangles, vec![[0, 1, 2], [0, 1, 2]]);
    }
}
