//! What skinning and animation need from a glTF 2.0 document (`.gltf`, `.glb`), as plain data:
//! the node hierarchy with the nodes' rest transforms, the skins, the skinned triangle
//! primitives and the animations. Nothing is evaluated here (`animate::skin` does that).
//!
//! The document is opened as [`crate::load`] opens it (the `gltf` crate, buffers next to the
//! file). Everything that the `gltf` crate would trust or unwrap is checked first: accessor
//! types, dimensions, counts and spans, the channels' target nodes and paths, joint indices
//! against their skin, key times against values (three values a key for `CUBICSPLINE`).
//! Every error is a [`MeshError`] naming the file and the element (`accessor 7`, `node 3`,
//! `animation 1 channel 4`, `mesh 0 primitive 0 JOINTS_0 vertex 12`) and the problem.
//!
//! Not read: morph target weights (channels with path `weights` are skipped: a skinned shape
//! here moves by its joints only), joint/weight sets beyond `JOINTS_0`/`WEIGHTS_0` (at most four
//! influences a vertex), meshes instanced by a node without a skin (they do not move with the
//! skeleton).

use crate::gltf_load::{check_accessor, invalid, node_matrix, open, read_indices, read_positions};
use crate::{io_reason, text};
use geometry::MeshError;
use glam::{DMat4, DQuat, DVec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::json::validation::Checked;
use gltf::mesh::Mode;
use std::path::Path;

/// A node's rest (local) transform, relative to its parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RestTransform {
    /// A full matrix (glTF `matrix`): not animatable by the spec.
    Matrix(DMat4),
    /// Translation, rotation (unit quaternion, normalized on reading) and scale: the matrix
    /// `T * R * S`.
    Trs {
        /// Translation.
        translation: DVec3,
        /// Rotation.
        rotation: DQuat,
        /// Scale.
        scale: DVec3,
    },
}

impl RestTransform {
    /// The local matrix.
    pub fn matrix(&self) -> DMat4 {
        match *self {
            RestTransform::Matrix(m) => m,
            RestTransform::Trs {
                translation,
                rotation,
                scale,
            } => DMat4::from_scale_rotation_translation(scale, rotation, translation),
        }
    }
}

/// A node of the hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfNode {
    /// The node's name, if any.
    pub name: Option<String>,
    /// Its parent (each node has at most one; the hierarchy has no cycle: both checked).
    pub parent: Option<usize>,
    /// Its rest transform.
    pub rest: RestTransform,
}

/// A skin: the joints (nodes) that move the vertices and their inverse bind matrices.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfSkin {
    /// The skin's name, if any.
    pub name: Option<String>,
    /// The joint nodes; a vertex's joint index `j` means node `joints[j]`.
    pub joints: Vec<usize>,
    /// One matrix a joint (the identity where the skin has no `inverseBindMatrices`).
    pub inverse_bind: Vec<DMat4>,
}

/// A triangle primitive of a mesh instanced by a node with a skin.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinnedPrimitive {
    /// The node that instances the mesh (its own transform is ignored by skinning, glTF 2.0
    /// 3.7.3.3).
    pub node: usize,
    /// The node's skin (index into [`SkinnedGltf::skins`]).
    pub skin: usize,
    /// The mesh.
    pub mesh: usize,
    /// The primitive within the mesh.
    pub primitive: usize,
    /// Vertex positions (bind pose).
    pub positions: Vec<DVec3>,
    /// `JOINTS_0`: four indices into the skin's joints a vertex (each checked in range).
    pub joints: Vec<[u16; 4]>,
    /// `WEIGHTS_0`: four weights a vertex (float, or normalized unsigned byte/short mapped to
    /// `[0, 1]`); finite, non-negative, not all zero; not renormalized here.
    pub weights: Vec<[f64; 4]>,
    /// Triangles (strips and fans triangulated), indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
}

/// A sampler's interpolation (glTF 2.0 3.11).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// Linear (slerp for rotations).
    Linear,
    /// The value of the last key at or before the time.
    Step,
    /// Cubic Hermite spline: each key has an in-tangent, a value and an out-tangent.
    CubicSpline,
}

/// The output values of a channel, by target path. For [`Interpolation::CubicSpline`] there
/// are three a key, in the order in-tangent, value, out-tangent; else one a key.
#[derive(Clone, Debug, PartialEq)]
pub enum Keys {
    /// Translations.
    Translation(Vec<DVec3>),
    /// Rotations (quaternions as stored; integer types mapped to `[-1, 1]`; not normalized,
    /// since CUBICSPLINE tangents are not unit quaternions).
    Rotation(Vec<DQuat>),
    /// Scales.
    Scale(Vec<DVec3>),
}

impl Keys {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Keys::Translation(v) | Keys::Scale(v) => v.len(),
            Keys::Rotation(v) => v.len(),
        }
    }

    /// No values?
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One animated property of one node.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// The target node.
    pub node: usize,
    /// The sampler's interpolation.
    pub interpolation: Interpolation,
    /// Key times in seconds: finite, at least one, non-decreasing.
    pub times: Vec<f64>,
    /// The values (`times.len()` of them, three times that for CUBICSPLINE).
    pub keys: Keys,
}

/// An animation: its channels (morph weight channels skipped).
#[derive(Clone, Debug, PartialEq)]
pub struct GltfAnimation {
    /// The name, if any.
    pub name: Option<String>,
    /// The channels.
    pub channels: Vec<Channel>,
}

/// Everything skinning and animation need from a glTF document.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinnedGltf {
    /// Every node of the document, by index.
    pub nodes: Vec<GltfNode>,
    /// Every skin, by index.
    pub skins: Vec<GltfSkin>,
    /// The triangle primitives of every node that has both a mesh and a skin.
    pub primitives: Vec<SkinnedPrimitive>,
    /// Every animation, in the document's order.
    pub animations: Vec<GltfAnimation>,
}

/// Reads the file `path` (see the module docs).
pub fn read(path: &Path) -> Result<SkinnedGltf, MeshError> {
    let bytes = std::fs::read(path).map_err(|e| MeshError::Io {
        path: path.to_path_buf(),
        message: io_reason(&e),
    })?;
    parse(path, &bytes)
}

/// Parses the document `bytes` of the file `path` (external buffers are looked up next to it).
pub fn parse(path: &Path, bytes: &[u8]) -> Result<SkinnedGltf, MeshError> {
    let (document, buffers) = open(path, bytes)?;
    let nodes = read_nodes(path, &document)?;
    let skins = document
        .skins()
        .map(|s| read_skin(path, &s, &buffers))
        .collect::<Result<Vec<_>, _>>()?;
    let mut primitives = Vec::new();
    for node in document.nodes() {
        let (Some(mesh), Some(skin)) = (node.mesh(), node.skin()) else {
            continue;
        };
        let joints = skins[skin.index()].joints.len();
        for prim in mesh.primitives() {
            let at = Place {
                node: node.index(),
                skin: skin.index(),
                joints,
            };
            if let Some(p) = read_primitive(path, &prim, mesh.index(), at, &buffers)? {
                primitives.push(p);
            }
        }
    }
    let animations = read_animations(path, &document, &buffers)?;
    Ok(SkinnedGltf {
        nodes,
        skins,
        primitives,
        animations,
    })
}

/// The nodes with their parents; a node with two parents or a cycle is an error.
fn read_nodes(path: &Path, document: &gltf::Document) -> Result<Vec<GltfNode>, MeshError> {
    let n = document.nodes().len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for node in document.nodes() {
        for c in node.children() {
            if let Some(p) = parent[c.index()] {
                return Err(invalid(
                    path,
                    &format!("node {}", c.index()),
                    format!("two parents: nodes {p} and {}", node.index()),
                ));
            }
            parent[c.index()] = Some(node.index());
        }
    }
    for start in 0..n {
        let (mut at, mut steps) = (start, 0);
        while let Some(p) = parent[at] {
            steps += 1;
            if steps > n {
                return Err(invalid(
                    path,
                    &format!("node {start}"),
                    "the node hierarchy has a cycle".to_string(),
                ));
            }
            at = p;
        }
    }
    let nodes = document.nodes().map(|node| {
        let rest = match node.transform() {
            gltf::scene::Transform::Matrix { .. } => RestTransform::Matrix(node_matrix(&node)),
            gltf::scene::Transform::Decomposed {
                translation,
                rotation,
                scale,
            } => RestTransform::Trs {
                translation: DVec3::from_array(translation.map(f64::from)),
                rotation: unit_or_identity(DQuat::from_array(rotation.map(f64::from))),
                scale: DVec3::from_array(scale.map(f64::from)),
            },
        };
        GltfNode {
            name: node.name().map(str::to_string),
            parent: parent[node.index()],
            rest,
        }
    });
    let nodes: Vec<GltfNode> = nodes.collect();
    for (i, node) in nodes.iter().enumerate() {
        if !node.rest.matrix().is_finite() {
            return Err(invalid(
                path,
                &format!("node {i}"),
                "a rest transform that is not finite".to_string(),
            ));
        }
    }
    Ok(nodes)
}

/// `q` normalized; the identity for a zero (or not finite) quaternion, as `crate::load` reads
/// it.
fn unit_or_identity(q: DQuat) -> DQuat {
    let l = q.length_squared();
    if l > 0.0 && l.is_finite() {
        q.normalize()
    } else {
        DQuat::IDENTITY
    }
}

/// Where a primitive sits: its node, the node's skin and the skin's joint count.
#[derive(Clone, Copy)]
struct Place {
    node: usize,
    skin: usize,
    joints: usize,
}

/// The joints and inverse bind matrices of a skin.
fn read_skin(
    path: &Path,
    skin: &gltf::Skin<'_>,
    buffers: &[gltf::buffer::Data],
) -> Result<GltfSkin, MeshError> {
    let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
    let inverse_bind = match skin.inverse_bind_matrices() {
        None => vec![DMat4::IDENTITY; joints.len()],
        Some(acc) => {
            let element = format!(
                "skin {} inverseBindMatrices (accessor {})",
                skin.index(),
                acc.index()
            );
            let m: Vec<[[f32; 4]; 4]> =
                read_accessor(&acc, buffers, DataType::F32, Dimensions::Mat4)
                    .map_err(|msg| invalid(path, &element, msg))?;
            if m.len() != joints.len() {
                return Err(invalid(
                    path,
                    &element,
                    format!("{} matrices for {} joints", m.len(), joints.len()),
                ));
            }
            let m: Vec<DMat4> = m
                .iter()
                .map(|c| DMat4::from_cols_array_2d(&c.map(|r| r.map(f64::from))))
                .collect();
            if let Some(k) = m.iter().position(|m| !m.is_finite()) {
                return Err(invalid(path, &element, format!("matrix {k} is not finite")));
            }
            m
        }
    };
    Ok(GltfSkin {
        name: skin.name().map(str::to_string),
        joints,
        inverse_bind,
    })
}

/// A skinned triangle primitive (`None` for points and lines).
fn read_primitive(
    path: &Path,
    prim: &gltf::Primitive<'_>,
    mesh: usize,
    at: Place,
    buffers: &[gltf::buffer::Data],
) -> Result<Option<SkinnedPrimitive>, MeshError> {
    let element = format!("mesh {mesh} primitive {}", prim.index());
    let bad = |message: String| invalid(path, &element, message);
    let mode = prim.mode();
    if !matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    ) {
        return Ok(None);
    }
    let raw = read_positions(prim, buffers).map_err(bad)?;
    let mut positions = Vec::with_capacity(raw.len());
    for (k, p) in raw.iter().enumerate() {
        let p = text::point(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
            .map_err(|msg| invalid(path, &format!("{element} vertex {k}"), msg))?;
        positions.push(p);
    }
    let n = positions.len();
    let indices = read_indices(prim, buffers, n).map_err(bad)?;
    if let Some(&i) = indices.iter().find(|&&i| i as usize >= n) {
        return Err(bad(format!(
            "index {i} is out of range: the primitive has {n} vertices"
        )));
    }
    let mut soup = crate::gltf_load::Soup::default();
    soup.add_triangles(mode, &indices, 0, false).map_err(bad)?;
    let joints = read_joints(path, prim, &element, at.joints, n, buffers)?;
    let weights = read_weights(path, prim, &element, n, buffers)?;
    Ok(Some(SkinnedPrimitive {
        node: at.node,
        skin: at.skin,
        mesh,
        primitive: prim.index(),
        positions,
        joints,
        weights,
        triangles: soup.triangles,
    }))
}

/// `JOINTS_0`, each index checked against the skin's `joints` count.
fn read_joints(
    path: &Path,
    prim: &gltf::Primitive<'_>,
    element: &str,
    joints: usize,
    n: usize,
    buffers: &[gltf::buffer::Data],
) -> Result<Vec<[u16; 4]>, MeshError> {
    let Some(acc) = prim.get(&gltf::Semantic::Joints(0)) else {
        return Err(invalid(path, element, "no JOINTS_0 attribute".to_string()));
    };
    let what = format!("{element} JOINTS_0 (accessor {})", acc.index());
    let out: Vec<[u16; 4]> = match acc.data_type() {
        DataType::U8 => read_accessor::<[u8; 4]>(&acc, buffers, DataType::U8, Dimensions::Vec4)
            .map(|v| v.into_iter().map(|j| j.map(u16::from)).collect()),
        DataType::U16 => read_accessor(&acc, buffers, DataType::U16, Dimensions::Vec4),
        t => Err(format!("unsigned byte or short expected, found {t:?}")),
    }
    .map_err(|msg| invalid(path, &what, msg))?;
    count_matches(path, &what, out.len(), n)?;
    for (k, j) in out.iter().enumerate() {
        if let Some(&bad) = j.iter().find(|&&j| usize::from(j) >= joints) {
            return Err(invalid(
                path,
                &format!("{element} JOINTS_0 vertex {k}"),
                format!("joint {bad} is out of range: the skin has {joints} joints"),
            ));
        }
    }
    Ok(out)
}

/// `WEIGHTS_0` as `f64` (normalized integers mapped to `[0, 1]`), checked finite,
/// non-negative and not all zero.
fn read_weights(
    path: &Path,
    prim: &gltf::Primitive<'_>,
    element: &str,
    n: usize,
    buffers: &[gltf::buffer::Data],
) -> Result<Vec<[f64; 4]>, MeshError> {
    let Some(acc) = prim.get(&gltf::Semantic::Weights(0)) else {
        return Err(invalid(path, element, "no WEIGHTS_0 attribute".to_string()));
    };
    let what = format!("{element} WEIGHTS_0 (accessor {})", acc.index());
    let v4 = Dimensions::Vec4;
    let out: Vec<[f64; 4]> = match acc.data_type() {
        DataType::F32 => read_accessor::<[f32; 4]>(&acc, buffers, DataType::F32, v4)
            .map(|v| v.into_iter().map(|w| w.map(f64::from)).collect()),
        DataType::U8 if acc.normalized() => {
            read_accessor::<[u8; 4]>(&acc, buffers, DataType::U8, v4).map(|v| {
                v.into_iter()
                    .map(|w| w.map(|c| f64::from(c) / 255.0))
                    .collect()
            })
        }
        DataType::U16 if acc.normalized() => {
            read_accessor::<[u16; 4]>(&acc, buffers, DataType::U16, v4).map(|v| {
                v.into_iter()
                    .map(|w| w.map(|c| f64::from(c) / 65535.0))
                    .collect()
            })
        }
        t => Err(format!(
            "float or normalized unsigned byte/short expected, found {t:?}{}",
            if acc.normalized() {
                ""
            } else {
                " (not normalized)"
            }
        )),
    }
    .map_err(|msg| invalid(path, &what, msg))?;
    count_matches(path, &what, out.len(), n)?;
    for (k, w) in out.iter().enumerate() {
        if w.iter().any(|&w| !w.is_finite() || w < 0.0) || w.iter().sum::<f64>() <= 0.0 {
            return Err(invalid(
                path,
                &format!("{element} WEIGHTS_0 vertex {k}"),
                format!("weights {w:?}: each must be finite and non-negative, not all zero"),
            ));
        }
    }
    Ok(out)
}

/// An attribute has one value a vertex.
fn count_matches(path: &Path, what: &str, got: usize, n: usize) -> Result<(), MeshError> {
    if got == n {
        Ok(())
    } else {
        Err(invalid(
            path,
            what,
            format!("{got} values for {n} vertices (POSITION)"),
        ))
    }
}

/// Every animation's channels, from the JSON (the `gltf` crate unwraps a channel's node and
/// path unchecked: both are checked here first).
fn read_animations(
    path: &Path,
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
) -> Result<Vec<GltfAnimation>, MeshError> {
    let json = document.as_json();
    let nodes = json.nodes.len();
    let mut out = Vec::new();
    for (a, anim) in json.animations.iter().enumerate() {
        let mut channels = Vec::new();
        for (c, ch) in anim.channels.iter().enumerate() {
            let element = format!("animation {a} channel {c}");
            let node = ch.target.node.value();
            if node >= nodes {
                return Err(invalid(
                    path,
                    &element,
                    format!("target node {node} of {nodes}"),
                ));
            }
            let property = match ch.target.path {
                Checked::Valid(p) => p,
                Checked::Invalid => {
                    return Err(invalid(
                        path,
                        &element,
                        "an unknown target path".to_string(),
                    ))
                }
            };
            let Some(sampler) = anim.samplers.get(ch.sampler.value()) else {
                return Err(invalid(
                    path,
                    &element,
                    format!("sampler {} of {}", ch.sampler.value(), anim.samplers.len()),
                ));
            };
            let source = Source {
                document,
                buffers,
                element: &element,
            };
            if let Some(channel) = read_channel(path, source, node, property, sampler)? {
                channels.push(channel);
            }
        }
        out.push(GltfAnimation {
            name: anim.name.clone(),
            channels,
        });
    }
    Ok(out)
}

/// What reading a channel needs besides its JSON.
#[derive(Clone, Copy)]
struct Source<'d> {
    document: &'d gltf::Document,
    buffers: &'d [gltf::buffer::Data],
    element: &'d str,
}

/// One channel (`None` for morph target weights: not read).
fn read_channel(
    path: &Path,
    src: Source<'_>,
    node: usize,
    property: gltf::animation::Property,
    sampler: &gltf::json::animation::Sampler,
) -> Result<Option<Channel>, MeshError> {
    use gltf::animation::{Interpolation as I, Property as P};
    let element = src.element;
    let interpolation = match sampler.interpolation {
        Checked::Valid(I::Linear) => Interpolation::Linear,
        Checked::Valid(I::Step) => Interpolation::Step,
        Checked::Valid(I::CubicSpline) => Interpolation::CubicSpline,
        Checked::Invalid => {
            return Err(invalid(
                path,
                element,
                "an unknown interpolation".to_string(),
            ))
        }
    };
    let accessor = |i: usize| {
        src.document
            .accessors()
            .nth(i)
            .ok_or_else(|| invalid(path, element, format!("accessor {i} does not exist")))
    };
    let input = accessor(sampler.input.value())?;
    let in_element = format!("{element} input (accessor {})", input.index());
    let times: Vec<f32> = read_accessor(&input, src.buffers, DataType::F32, Dimensions::Scalar)
        .map_err(|msg| invalid(path, &in_element, msg))?;
    let times: Vec<f64> = times.into_iter().map(f64::from).collect();
    if let Some(k) =
        (0..times.len()).find(|&k| !times[k].is_finite() || (k > 0 && times[k] < times[k - 1]))
    {
        return Err(invalid(
            path,
            &in_element,
            format!("key time {k} ({}) is not finite or decreases", times[k]),
        ));
    }
    let output = accessor(sampler.output.value())?;
    let out_element = format!("{element} output (accessor {})", output.index());
    let keys = match property {
        P::Translation => read_vec3(&output, src.buffers).map(Keys::Translation),
        P::Scale => read_vec3(&output, src.buffers).map(Keys::Scale),
        P::Rotation => read_rotations(&output, src.buffers).map(Keys::Rotation),
        P::MorphTargetWeights => return Ok(None),
    }
    .map_err(|msg| invalid(path, &out_element, msg))?;
    let per_key = if interpolation == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    if keys.len() != per_key * times.len() {
        return Err(invalid(
            path,
            &out_element,
            format!(
                "{} values for {} key times ({per_key} a key for {interpolation:?})",
                keys.len(),
                times.len()
            ),
        ));
    }
    Ok(Some(Channel {
        node,
        interpolation,
        times,
        keys,
    }))
}

/// Finite `f32` vec3 values.
fn read_vec3(
    acc: &gltf::Accessor<'_>,
    buffers: &[gltf::buffer::Data],
) -> Result<Vec<DVec3>, String> {
    let v: Vec<[f32; 3]> = read_accessor(acc, buffers, DataType::F32, Dimensions::Vec3)?;
    let v: Vec<DVec3> = v
        .iter()
        .map(|a| DVec3::from_array(a.map(f64::from)))
        .collect();
    match v.iter().position(|p| !p.is_finite()) {
        Some(k) => Err(format!("value {k} is not finite")),
        None => Ok(v),
    }
}

/// Rotations as float or normalized integers (glTF 2.0 3.11: `c / 127`, `c / 255`,
/// `c / 32767`, `c / 65535`, clamped to `-1`), finite.
fn read_rotations(
    acc: &gltf::Accessor<'_>,
    buffers: &[gltf::buffer::Data],
) -> Result<Vec<DQuat>, String> {
    let v4 = Dimensions::Vec4;
    let q: Vec<[f64; 4]> = match acc.data_type() {
        DataType::F32 => read_accessor::<[f32; 4]>(acc, buffers, DataType::F32, v4)
            .map(|v| v.into_iter().map(|q| q.map(f64::from)).collect()),
        DataType::I8 => read_accessor::<[i8; 4]>(acc, buffers, DataType::I8, v4).map(|v| {
            v.into_iter()
                .map(|q| q.map(|c| (f64::from(c) / 127.0).max(-1.0)))
                .collect()
        }),
        DataType::U8 => read_accessor::<[u8; 4]>(acc, buffers, DataType::U8, v4).map(|v| {
            v.into_iter()
                .map(|q| q.map(|c| f64::from(c) / 255.0))
                .collect()
        }),
        DataType::I16 => read_accessor::<[i16; 4]>(acc, buffers, DataType::I16, v4).map(|v| {
            v.into_iter()
                .map(|q| q.map(|c| (f64::from(c) / 32767.0).max(-1.0)))
                .collect()
        }),
        DataType::U16 => read_accessor::<[u16; 4]>(acc, buffers, DataType::U16, v4).map(|v| {
            v.into_iter()
                .map(|q| q.map(|c| f64::from(c) / 65535.0))
                .collect()
        }),
        t => Err(format!("rotations of type {t:?}")),
    }?;
    let q: Vec<DQuat> = q.into_iter().map(DQuat::from_array).collect();
    match q.iter().position(|q| !q.is_finite()) {
        Some(k) => Err(format!("value {k} is not finite")),
        None => Ok(q),
    }
}

/// The elements of a non-sparse accessor of type `ty` and dimensions `dim` (checked, as is
/// its span within its buffer view), all in its buffer.
fn read_accessor<T: gltf::accessor::Item + Copy>(
    acc: &gltf::Accessor<'_>,
    buffers: &[gltf::buffer::Data],
    ty: DataType,
    dim: Dimensions,
) -> Result<Vec<T>, String> {
    check_accessor(acc, ty, dim)?;
    if std::mem::size_of::<T>() != acc.size() {
        return Err(format!(
            "elements of {} bytes, expected {}",
            acc.size(),
            std::mem::size_of::<T>()
        ));
    }
    if acc.sparse().is_some() {
        return Err("sparse accessors are not read here".to_string());
    }
    let Some(view) = acc.view() else {
        return Err("no buffer view".to_string());
    };
    let stride = view.stride().unwrap_or(acc.size());
    let end = (acc.count() - 1)
        .checked_mul(stride)
        .and_then(|s| s.checked_add(acc.size()))
        .and_then(|s| s.checked_add(acc.offset()));
    if end.is_none_or(|e| e > view.length()) {
        return Err(format!(
            "{} elements from byte {} (stride {stride}) overrun the buffer view of {} bytes",
            acc.count(),
            acc.offset(),
            view.length()
        ));
    }
    let get = |b: gltf::Buffer<'_>| buffers.get(b.index()).map(|d| &d[..]);
    let values: Vec<T> = gltf::accessor::Iter::<T>::new(acc.clone(), get)
        .ok_or_else(|| "the data lies outside its buffer".to_string())?
        .collect();
    if values.len() != acc.count() {
        return Err(format!(
            "{} of its {} elements in the buffer",
            values.len(),
            acc.count()
        ));
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The workspace's skinned bar (two joints, a LINEAR and a STEP animation).
    const BAR: &str = include_str!("../../../fixtures/skinned-bar.gltf");

    /// The error message of parsing the bar with `from` replaced by `to` (once).
    fn error_of(from: &str, to: &str) -> String {
        assert!(BAR.contains(from), "{from}");
        let text = BAR.replacen(from, to, 1);
        parse(Path::new("bar.gltf"), text.as_bytes())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn the_bar_reads() {
        let d = parse(Path::new("bar.gltf"), BAR.as_bytes()).unwrap();
        assert_eq!(d.nodes.len(), 3);
        assert_eq!(d.nodes[1].parent, Some(0));
        assert_eq!(d.nodes[1].rest.matrix().w_axis.x, 2.0);
        assert_eq!(d.skins[0].joints, vec![0, 1]);
        assert_eq!(d.skins[0].inverse_bind[1].w_axis.x, -2.0);
        let p = &d.primitives[0];
        assert_eq!((p.node, p.skin, p.positions.len()), (2, 0, 36));
        assert_eq!(p.triangles.len(), 68);
        assert_eq!(p.joints[0], [0, 1, 0, 0]);
        assert_eq!(p.weights[0], [1.0, 0.0, 0.0, 0.0]);
        let names: Vec<_> = d.animations.iter().map(|a| a.name.as_deref()).collect();
        assert_eq!(names, [Some("Bend"), Some("Hold")]);
        let c = &d.animations[0].channels[0];
        assert_eq!((c.node, c.interpolation), (1, Interpolation::Linear));
        assert_eq!(c.times, vec![0.0, 1.0]);
        assert!(matches!(&c.keys, Keys::Rotation(q) if q.len() == 2));
        assert_eq!(
            d.animations[1].channels[0].interpolation,
            Interpolation::Step
        );
    }

    #[test]
    fn a_channel_target_out_of_range_is_named() {
        let e = error_of(
            "\"node\": 1,\n      \"path\"",
            "\"node\": 7,\n      \"path\"",
        );
        assert!(
            e.contains("bar.gltf")
                && e.contains("animation 0 channel 0")
                && e.contains("target node 7 of 3"),
            "{e}"
        );
    }

    #[test]
    fn cubic_spline_needs_three_values_a_key() {
        let e = error_of("\"LINEAR\"", "\"CUBICSPLINE\"");
        assert!(
            e.contains("animation 0 channel 0 output (accessor 6)")
                && e.contains("2 values for 2 key times (3 a key for CubicSpline)"),
            "{e}"
        );
    }

    #[test]
    fn a_joint_out_of_its_skin_is_named() {
        let e = error_of(
            "\"joints\": [\n    0,\n    1\n   ],\n   \"inverseBindMatrices\": 4,",
            "\"joints\": [\n    0\n   ],",
        );
        assert!(
            e.contains("mesh 0 primitive 0 JOINTS_0 vertex 0")
                && e.contains("joint 1 is out of range: the skin has 1 joints"),
            "{e}"
        );
        // one inverse bind matrix a joint
        let e = error_of(
            "\"joints\": [\n    0,\n    1\n   ],",
            "\"joints\": [\n    0\n   ],",
        );
        assert!(
            e.contains("skin 0 inverseBindMatrices (accessor 4)")
                && e.contains("2 matrices for 1 joints"),
            "{e}"
        );
    }

    #[test]
    fn a_node_with_two_parents_is_named() {
        let e = error_of(
            "\"name\": \"bar\",",
            "\"name\": \"bar\", \"children\": [1],",
        );
        assert!(e.contains("node 1") && e.contains("two parents"), "{e}");
    }

    #[test]
    fn an_unknown_target_path_is_an_error() {
        let e = error_of("\"path\": \"rotation\"", "\"path\": \"spin\"");
        assert!(e.contains("bar.gltf"), "{e}");
    }
}
