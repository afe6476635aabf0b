//! An animated glTF 2.0 binary (`.glb`) of rigid pieces (`vcvt animate simulate`): one node per
//! piece, its mesh the piece's triangles in its own coordinates (flat shaded: every triangle
//! its own three vertices and face normal), animated by translation and rotation channels
//! (LINEAR: glTF viewers slerp the rotations) and, for pieces that appear or vanish, a scale
//! channel of 1 / 0 (STEP). A piece whose shape morphs (thesis 6.2.7.3) carries one morph
//! target, the displacement of its vertices to their end positions, and a `weights` channel
//! (LINEAR): exact for morphs whose vertices move linearly, as the Minkowski morph's do. Pieces
//! with the same vertex and triangle slices share one mesh (the ghosts of time persistence).
//! All floats are `f32`, as glTF's accessors are.

use glam::{DQuat, DVec3};
use gltf::binary::{Glb, Header};
use serde_json::{json, Value};
use std::borrow::Cow;
use std::io::{self, Write};

/// One rigid piece: its triangles, in the coordinates its poses move.
#[derive(Clone, Debug)]
pub struct RigidNode<'a> {
    /// The node's name.
    pub name: String,
    /// Vertex positions.
    pub vertices: &'a [DVec3],
    /// Triangles (counter-clockwise seen from outside).
    pub triangles: &'a [[u32; 3]],
    /// A morph: the vertices' positions at its end (as many as `vertices`), reached linearly
    /// as the node's weight goes from 0 to 1. The flat normals are those halfway.
    pub morph: Option<&'a [DVec3]>,
}

/// Rigid pieces and their poses over time.
#[derive(Clone, Debug)]
pub struct RigidAnimation<'a> {
    /// The pieces.
    pub nodes: Vec<RigidNode<'a>>,
    /// Key times in seconds, increasing.
    pub times: Vec<f64>,
    /// Per key time, per node: the pose `x -> rot * x + trans`.
    pub poses: Vec<Vec<(DQuat, DVec3)>>,
    /// Per key time, per node: whether it is shown (`None`: always).
    pub visible: Option<Vec<Vec<bool>>>,
    /// Per key time, per node: the morph's weight in [0, 1] (read for morphing nodes only;
    /// `None`: 0 throughout).
    pub weights: Option<Vec<Vec<f64>>>,
}

/// Why an animation cannot be written: the lengths disagree, a time does not increase, a
/// triangle names a missing vertex, or a number is not finite.
fn invalid(what: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, what)
}

/// The binary buffer under construction, with the JSON's views and accessors.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    /// Appends `floats` as one buffer view and one accessor of `kind` ("SCALAR", "VEC3",
    /// "VEC4"), with `min` / `max` when asked; its index.
    fn floats(
        &mut self,
        floats: &[f32],
        kind: &str,
        width: usize,
        bounds: bool,
        target: Option<u32>,
    ) -> usize {
        let offset = self.bin.len();
        for f in floats {
            self.bin.extend_from_slice(&f.to_le_bytes());
        }
        let mut view = json!({"buffer": 0, "byteOffset": offset, "byteLength": floats.len() * 4});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        self.views.push(view);
        let mut acc = json!({
            "bufferView": self.views.len() - 1,
            "componentType": 5126,
            "count": floats.len() / width,
            "type": kind,
        });
        if bounds {
            let (lo, hi) = min_max(floats, width);
            acc["min"] = json!(lo);
            acc["max"] = json!(hi);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }
}

/// Per component, the least and largest of `floats` read `width` at a time.
fn min_max(floats: &[f32], width: usize) -> (Vec<f32>, Vec<f32>) {
    let mut lo = vec![f32::INFINITY; width];
    let mut hi = vec![f32::NEG_INFINITY; width];
    for chunk in floats.chunks(width) {
        for (k, &v) in chunk.iter().enumerate() {
            lo[k] = lo[k].min(v);
            hi[k] = hi[k].max(v);
        }
    }
    (lo, hi)
}

/// A piece's flat-shaded corners: positions, unit face normals (of the positions halfway
/// through the morph, if any; a degenerate triangle gets `+z`) and the morph's displacements.
fn corners(node: &RigidNode<'_>) -> io::Result<Corners> {
    let end = node.morph.unwrap_or(node.vertices);
    if end.len() != node.vertices.len() {
        return Err(invalid(format!(
            "{}: {} morph positions for {} vertices",
            node.name,
            end.len(),
            node.vertices.len()
        )));
    }
    let mut c = Corners::default();
    for t in node.triangles {
        let v = t.map(|i| node.vertices.get(i as usize).copied());
        let [Some(a), Some(b), Some(cc)] = v else {
            return Err(invalid(format!(
                "{}: a triangle names a missing vertex",
                node.name
            )));
        };
        let e = t.map(|i| end[i as usize]);
        let [ma, mb, mc] = [(a + e[0]) / 2.0, (b + e[1]) / 2.0, (cc + e[2]) / 2.0];
        let n = (mb - ma).cross(mc - ma).try_normalize().unwrap_or(DVec3::Z);
        for (p, q) in [a, b, cc].into_iter().zip(e) {
            if !(p.is_finite() && q.is_finite()) {
                return Err(invalid(format!("{}: a vertex is not finite", node.name)));
            }
            let d = q - p;
            c.pos.extend([p.x as f32, p.y as f32, p.z as f32]);
            c.nor.extend([n.x as f32, n.y as f32, n.z as f32]);
            c.delta.extend([d.x as f32, d.y as f32, d.z as f32]);
        }
    }
    Ok(c)
}

/// Flat-shaded corners: positions, normals, morph displacements (3 floats each a corner).
#[derive(Default)]
struct Corners {
    pos: Vec<f32>,
    nor: Vec<f32>,
    delta: Vec<f32>,
}

/// The mesh of `node`, its corners into `b`: one primitive, and one morph target if it morphs.
fn mesh(b: &mut Builder, node: &RigidNode<'_>) -> io::Result<Value> {
    let c = corners(node)?;
    let p = b.floats(&c.pos, "VEC3", 3, true, Some(34962));
    let n = b.floats(&c.nor, "VEC3", 3, false, Some(34962));
    let mut primitive = json!({"attributes": {"POSITION": p, "NORMAL": n}, "material": 0});
    let mut mesh = json!({});
    // (the node carries the morph's initial weight: a mesh's would be overridden)
    if node.morph.is_some() {
        let d = b.floats(&c.delta, "VEC3", 3, true, Some(34962));
        primitive["targets"] = json!([{"POSITION": d}]);
    }
    mesh["primitives"] = json!([primitive]);
    Ok(mesh)
}

/// Checks the lengths and the times.
fn check(anim: &RigidAnimation<'_>) -> io::Result<()> {
    let n = anim.nodes.len();
    if anim.times.is_empty() || anim.poses.len() != anim.times.len() {
        return Err(invalid(format!(
            "{} key times and {} pose sets",
            anim.times.len(),
            anim.poses.len()
        )));
    }
    if let Some(k) = anim.poses.iter().position(|p| p.len() != n) {
        return Err(invalid(format!(
            "key {k}: poses of {} nodes, not {n}",
            anim.poses[k].len()
        )));
    }
    if let Some(v) = &anim.visible {
        if v.len() != anim.times.len() || v.iter().any(|f| f.len() != n) {
            return Err(invalid("visibility lengths differ from the poses'".into()));
        }
    }
    if let Some(w) = &anim.weights {
        let bad = w.len() != anim.times.len()
            || w.iter().any(|f| f.len() != n)
            || w.iter().flatten().any(|x| !(0.0..=1.0).contains(x));
        if bad {
            return Err(invalid(
                "morph weights: lengths differ from the poses' or a weight is outside [0, 1]"
                    .into(),
            ));
        }
    }
    let increasing = anim.times.windows(2).all(|w| (w[0] as f32) < (w[1] as f32));
    if !increasing || !anim.times.iter().all(|t| t.is_finite()) {
        return Err(invalid("key times must increase (as f32)".into()));
    }
    Ok(())
}

/// The animation channels of node `i`: translation, rotation (and scale), into `b`.
fn channels(
    b: &mut Builder,
    anim: &RigidAnimation<'_>,
    i: usize,
    input: usize,
    out: &mut Vec<Value>,
) -> io::Result<Vec<Value>> {
    let mut tr = Vec::with_capacity(anim.times.len() * 3);
    let mut rot = Vec::with_capacity(anim.times.len() * 4);
    for frame in &anim.poses {
        let (q, t) = frame[i];
        let q = q.normalize();
        if !(q.is_finite() && t.is_finite()) {
            return Err(invalid(format!(
                "{}: a pose is not finite",
                anim.nodes[i].name
            )));
        }
        tr.extend([t.x as f32, t.y as f32, t.z as f32]);
        rot.extend([q.x as f32, q.y as f32, q.z as f32, q.w as f32]);
    }
    let mut list = vec![
        (
            "translation",
            b.floats(&tr, "VEC3", 3, false, None),
            "LINEAR",
        ),
        ("rotation", b.floats(&rot, "VEC4", 4, false, None), "LINEAR"),
    ];
    if let Some(vis) = &anim.visible {
        let s: Vec<f32> = vis
            .iter()
            .flat_map(|f| [f32::from(u8::from(f[i])); 3])
            .collect();
        list.push(("scale", b.floats(&s, "VEC3", 3, false, None), "STEP"));
    }
    if let (Some(w), Some(_)) = (&anim.weights, anim.nodes[i].morph) {
        let s: Vec<f32> = w.iter().map(|f| f[i] as f32).collect();
        list.push(("weights", b.floats(&s, "SCALAR", 1, false, None), "LINEAR"));
    }
    let mut chans = Vec::new();
    for (path, output, interpolation) in list {
        out.push(json!({"input": input, "output": output, "interpolation": interpolation}));
        chans.push(json!({"sampler": out.len() - 1, "target": {"node": i, "path": path}}));
    }
    Ok(chans)
}

/// Writes `anim` as a `.glb`.
pub fn write_animated_glb(w: impl Write, anim: &RigidAnimation<'_>) -> io::Result<()> {
    check(anim)?;
    let mut b = Builder::default();
    let (mut meshes, mut nodes) = (Vec::new(), Vec::new());
    let mut shared = std::collections::HashMap::new();
    for (i, node) in anim.nodes.iter().enumerate() {
        let key = (
            node.vertices.as_ptr(),
            node.vertices.len(),
            node.triangles.as_ptr(),
            node.triangles.len(),
            node.morph.map(|m| m.as_ptr()),
        );
        let mesh = match shared.get(&key) {
            Some(&m) => m,
            None => {
                meshes.push(mesh(&mut b, node)?);
                shared.insert(key, meshes.len() - 1);
                meshes.len() - 1
            }
        };
        let (q, t) = anim.poses[0][i];
        let q = q.normalize();
        let mut json = json!({
            "name": node.name, "mesh": mesh,
            "translation": [t.x, t.y, t.z], "rotation": [q.x, q.y, q.z, q.w],
        });
        if node.morph.is_some() {
            let w0 = anim.weights.as_ref().map_or(0.0, |w| w[0][i]);
            json["weights"] = json!([w0]);
        }
        nodes.push(json);
    }
    let times: Vec<f32> = anim.times.iter().map(|&t| t as f32).collect();
    let input = b.floats(&times, "SCALAR", 1, true, None);
    let (mut samplers, mut chans) = (Vec::new(), Vec::new());
    for i in 0..anim.nodes.len() {
        chans.extend(channels(&mut b, anim, i, input, &mut samplers)?);
    }
    let root = json!({
        "asset": {"version": "2.0", "generator": "vcvt (animate::simulate)"},
        "scene": 0,
        "scenes": [{"nodes": (0..anim.nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.55, 0.3, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.8}}],
        "accessors": b.accessors,
        "bufferViews": b.views,
        "buffers": [{"byteLength": b.bin.len()}],
        "animations": [{"name": "simulation", "samplers": samplers, "channels": chans}],
    });
    let json = serde_json::to_vec(&root).map_err(io::Error::other)?;
    let glb = Glb {
        header: Header {
            magic: *b"glTF",
            version: 2,
            length: 0,
        },
        json: Cow::Owned(json),
        bin: Some(Cow::Owned(b.bin)),
    };
    glb.to_writer(w).map_err(io::Error::other)
}
