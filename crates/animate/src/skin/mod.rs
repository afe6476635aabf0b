//! Moving shapes whose truth is known (thesis 6.2.3: the input sequences): a skinned, animated
//! glTF, or any closed mesh with procedural bones, evaluated at any time: its surface and the
//! true path of any material point.
//!
//! - [`Skinned::from_gltf`]: the skinned primitives of a glTF (read by
//!   [`mesh_io::gltf_skin`]), one of its animations.
//! - [`Skinned::procedural_bar`], [`Skinned::rigged`], [`Skinned::bending`]: sequences of our
//!   own (a bending bar; any closed mesh with bones given as segments, weights by distance to
//!   them; any closed mesh bending in its middle).
//! - [`Skinned::surface`]: the surface at time `t` by linear blend skinning,
//!   `v(t) = (sum_k w_k J_k(t)) v` with the joint matrices `J_k = global(joint_k) *
//!   inverse_bind_k` (glTF 2.0 3.7.3.3; the skinned mesh's own node transform is ignored).
//! - [`Skinned::carry`] and [`Material::at`]: material points, surface or interior, moved with
//!   the shape.
//!
//! Choices (see `docs/decisions/0014-skinned-sequences.md`):
//!
//! - **Merging.** glTF splits vertices along seams of normals and texture coordinates; the
//!   vertices with bit-identical bind-pose positions are merged (the Fox becomes one closed
//!   manifold), the unreferenced ones dropped. The members' influences are averaged (and
//!   renormalized); [`Skinned::merge_report`] says whether they agreed (on the Fox they do).
//!   The merged mesh must pass [`geometry::mesh::validate`] in the bind pose, else
//!   [`SkinError::MergedMesh`].
//! - **Interior weights.** A material point inside takes the influences of its closest surface
//!   point at the time it is given (the barycentric blend of that triangle's vertex
//!   influences, renormalized): the motion of a point is then the skinning of its nearest skin,
//!   continuous in time and exact on the surface (a surface vertex moves exactly as
//!   [`Skinned::surface`]'s vertex, up to rounding). Alternatives such as harmonic weights
//!   would need a volume mesh. The price: across the medial axis the closest surface point
//!   jumps, so two nearby interior points there may follow different joints. Of a frame that
//!   intersects itself, a point off the surface looks only at the triangles that bound the
//!   volume: a leg pressed into the body puts leg triangles inside it, and the body's inside
//!   there would follow the leg (measured on the Fox's `Run` frame 0, decision 0015).
//! - **Ends.** Before the first key and after the last a sampler holds its end value (glTF
//!   2.0); times outside `[0, duration]` are not wrapped (a caller wanting a loop takes `t`
//!   modulo [`Skinned::duration`]).
//!
//! - **Posed frames may intersect themselves.** Skinning does not keep a surface embedded: the
//!   Fox's `Run` and `Walk` frames all self-intersect (up to 2.8% of its bounding-box diagonal
//!   deep), so [`Skinned::surface`] is not validated; the decision record gives the numbers and
//!   the way round (the exact clipper with the winding number as multiplicity, decision 0016).
//!
//! Samplers (glTF 2.0 Appendix C) are in [`sample`].

mod material;
mod merge;
mod procedural;
mod rig;
pub mod sample;

pub use material::Material;
pub use merge::{Influence, MergeReport};
pub use procedural::{bar_joint_angle, BarSpec};
pub use rig::{Bone, Pose};

use geometry::{MeshError, TriMesh};
use glam::{DMat4, DVec3};
use mesh_io::gltf_skin::SkinnedGltf;
use rig::{GltfRig, Rig};
use std::path::{Path, PathBuf};

/// Why a skinned sequence could not be made.
#[derive(Clone, Debug, PartialEq)]
pub enum SkinError {
    /// The file has no node with both a mesh and a skin.
    NoSkin {
        /// The file.
        path: PathBuf,
    },
    /// The file has no animation.
    NoAnimation {
        /// The file.
        path: PathBuf,
    },
    /// No animation has the name asked for.
    UnknownAnimation {
        /// The file.
        path: PathBuf,
        /// The name asked for.
        name: String,
        /// The animations' names (unnamed ones as `animation N`).
        available: Vec<String>,
    },
    /// The file could not be read (it names the file and the element).
    Mesh(Box<MeshError>),
    /// The skinned mesh, coincident vertices merged, does not bound a volume in its rest pose.
    MergedMesh {
        /// The file, `None` for a procedural mesh.
        path: Option<PathBuf>,
        /// What validation found.
        source: Box<MeshError>,
    },
    /// Procedural bones or motion that cannot be used.
    Rig {
        /// What is wrong.
        what: String,
    },
}

impl std::fmt::Display for SkinError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SkinError::NoSkin { path } => write!(
                f,
                "{}: has no skin (no node with both a mesh and a skin)",
                path.display()
            ),
            SkinError::NoAnimation { path } => {
                write!(f, "{}: has no animation", path.display())
            }
            SkinError::UnknownAnimation {
                path,
                name,
                available,
            } => write!(
                f,
                "{}: no animation named '{name}' (the animations: {})",
                path.display(),
                available
                    .iter()
                    .map(|a| format!("'{a}'"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            SkinError::Mesh(e) => write!(f, "{e}"),
            SkinError::MergedMesh { path, source } => write!(
                f,
                "{}the skinned mesh, coincident vertices merged, does not bound a volume: {source}",
                path.as_ref()
                    .map(|p| format!("{}: ", p.display()))
                    .unwrap_or_default()
            ),
            SkinError::Rig { what } => write!(f, "procedural rig: {what}"),
        }
    }
}

impl std::error::Error for SkinError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SkinError::Mesh(e) | SkinError::MergedMesh { source: e, .. } => Some(e.as_ref()),
            _ => None,
        }
    }
}

impl From<MeshError> for SkinError {
    fn from(e: MeshError) -> Self {
        SkinError::Mesh(Box::new(e))
    }
}

/// A skinned shape and one motion of it: its merged rest mesh, each vertex's influences, the
/// joints' driver. Cheap to clone (the procedural motion is shared).
#[derive(Clone, Debug)]
pub struct Skinned {
    rest: TriMesh,
    influences: Vec<Influence>,
    rig: Rig,
    animations: Vec<String>,
    animation: usize,
    duration: f64,
    merge: MergeReport,
}

impl Skinned {
    /// The skinned primitives of the glTF `path` (every node with a mesh and a skin, every
    /// skin's joints) with its animation `animation` (`None`: the first).
    ///
    /// Errors: [`SkinError::Mesh`] (unreadable or malformed file), [`SkinError::NoSkin`],
    /// [`SkinError::NoAnimation`], [`SkinError::UnknownAnimation`] (listing the names),
    /// [`SkinError::MergedMesh`] (not closed, not manifold, self-intersecting, ...).
    pub fn from_gltf(path: &Path, animation: Option<&str>) -> Result<Skinned, SkinError> {
        let data = mesh_io::gltf_skin::read(path)?;
        Skinned::from_data(path, data, animation)
    }

    /// [`Skinned::from_gltf`] on data already read.
    pub fn from_data(
        path: &Path,
        data: SkinnedGltf,
        animation: Option<&str>,
    ) -> Result<Skinned, SkinError> {
        let no_skin = || SkinError::NoSkin {
            path: path.to_path_buf(),
        };
        if data.primitives.is_empty() {
            return Err(no_skin());
        }
        let names: Vec<String> = data
            .animations
            .iter()
            .enumerate()
            .map(|(k, a)| a.name.clone().unwrap_or_else(|| format!("animation {k}")))
            .collect();
        if names.is_empty() {
            return Err(SkinError::NoAnimation {
                path: path.to_path_buf(),
            });
        }
        let chosen =
            match animation {
                None => 0,
                Some(name) => names.iter().position(|n| n == name).ok_or_else(|| {
                    SkinError::UnknownAnimation {
                        path: path.to_path_buf(),
                        name: name.to_string(),
                        available: names.clone(),
                    }
                })?,
            };
        let (joints, positions, influences, triangles) = gather(&data);
        let channels = data.animations[chosen].channels.clone();
        let rig = GltfRig::new(data.nodes, joints, channels);
        let duration = rig.duration();
        let mut s = Skinned::assemble(
            Some(path),
            (positions, influences, triangles),
            Rig::Gltf(rig),
            names,
            duration,
        )?;
        s.animation = chosen;
        Ok(s)
    }

    /// Merges, validates and stores (shared by every constructor).
    fn assemble(
        path: Option<&Path>,
        (positions, influences, triangles): merge::Merged,
        rig: Rig,
        animations: Vec<String>,
        duration: f64,
    ) -> Result<Skinned, SkinError> {
        let ((vertices, influences, triangles), report) =
            merge::merge(&positions, &influences, &triangles);
        let merged_error = |source: MeshError| SkinError::MergedMesh {
            path: path.map(Path::to_path_buf),
            source: Box::new(source),
        };
        let n = vertices.len();
        let (rest, _) = geometry::mesh::validate(TriMesh {
            vertices,
            triangles,
        })
        .map_err(merged_error)?;
        if rest.vertices.len() != n {
            return Err(merged_error(MeshError::Empty { path: None }));
        }
        if let Some(v) = influences.iter().position(Vec::is_empty) {
            return Err(SkinError::Rig {
                what: format!("merged vertex {v} has no influence"),
            });
        }
        Ok(Skinned {
            rest,
            influences,
            rig,
            animations,
            animation: 0,
            duration,
            merge: report,
        })
    }

    /// The animations' names (unnamed ones `animation N`, N from 0); one name for a procedural
    /// motion.
    pub fn animations(&self) -> &[String] {
        &self.animations
    }

    /// The name of the animation evaluated.
    pub fn animation(&self) -> &str {
        self.animations
            .get(self.animation)
            .map_or("", String::as_str)
    }

    /// The animation's length in seconds: the last key time of any of its channels (the
    /// motion's given duration for a procedural one).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The merged mesh in its bind (rest) pose: for a glTF the positions as stored (mesh
    /// coordinates), validated, outward.
    pub fn rest(&self) -> &TriMesh {
        &self.rest
    }

    /// Each rest vertex's influences (joint indices into [`Skinned::joint_matrices`]).
    pub fn influences(&self) -> &[Influence] {
        &self.influences
    }

    /// What merging coincident vertices found.
    pub fn merge_report(&self) -> &MergeReport {
        &self.merge
    }

    /// The joint matrices at `t` (glTF: `global(joint) * inverse_bind`; procedural: each bone's
    /// global motion).
    pub fn joint_matrices(&self, t: f64) -> Vec<DMat4> {
        self.rig.joint_matrices(t)
    }

    /// The surface at time `t` by linear blend skinning: the triangles of [`Skinned::rest`],
    /// every vertex moved by its blended matrix. Not validated (a pose may intersect itself).
    pub fn surface(&self, t: f64) -> TriMesh {
        let j = self.joint_matrices(t);
        TriMesh {
            vertices: self
                .rest
                .vertices
                .iter()
                .zip(&self.influences)
                .map(|(&v, inf)| merge::skin_point(&j, inf, v))
                .collect(),
            triangles: self.rest.triangles.clone(),
        }
    }
}

/// Every skinned primitive's joints (skins concatenated, each used once), vertices, influences
/// (joint indices into the concatenation) and triangles (into the concatenated vertices).
type Gathered = (
    Vec<(usize, DMat4)>,
    Vec<DVec3>,
    Vec<Influence>,
    Vec<[u32; 3]>,
);

/// See [`Gathered`].
fn gather(data: &SkinnedGltf) -> Gathered {
    let mut offset: Vec<Option<u32>> = vec![None; data.skins.len()];
    let mut joints: Vec<(usize, DMat4)> = Vec::new();
    let (mut positions, mut influences, mut triangles) = (Vec::new(), Vec::new(), Vec::new());
    for p in &data.primitives {
        let Some(skin) = data.skins.get(p.skin) else {
            continue;
        };
        let base = *offset[p.skin].get_or_insert_with(|| {
            let b = joints.len() as u32;
            joints.extend(
                skin.joints
                    .iter()
                    .copied()
                    .zip(skin.inverse_bind.iter().copied()),
            );
            b
        });
        let first = positions.len() as u32;
        positions.extend_from_slice(&p.positions);
        influences.extend(
            p.joints
                .iter()
                .zip(&p.weights)
                .map(|(j, w)| merge::normalized((0..4).map(|k| (base + u32::from(j[k]), w[k])))),
        );
        triangles.extend(p.triangles.iter().map(|t| t.map(|i| i + first)));
    }
    (joints, positions, influences, triangles)
}
