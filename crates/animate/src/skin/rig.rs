//! What moves the joints: a glTF node hierarchy driven by an animation, or procedural bones
//! driven by a function of time. Both give the joint matrices at a time.

use super::sample::{sample_rotation, sample_vec3};
use crate::Rigid;
use glam::{DMat4, DQuat, DVec3};
use mesh_io::gltf_skin::{Channel, GltfNode, Keys, RestTransform};
use std::sync::Arc;

/// A procedural bone: a segment in the rest pose (world coordinates), with its parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bone {
    /// The parent bone (an index smaller than this bone's own), `None` for a root.
    pub parent: Option<usize>,
    /// The joint the bone turns about (rest pose).
    pub head: DVec3,
    /// The bone's other end (rest pose): with `head`, the segment that the distance weights
    /// of [`super::Skinned::rigged`] measure to.
    pub tail: DVec3,
}

/// The motion of procedural bones: at time `t`, one [`Rigid`] a bone, its motion relative to
/// its parent's, about its own head, in the rest pose's axes (missing entries: identity).
pub type Pose = Arc<dyn Fn(f64) -> Vec<Rigid> + Send + Sync>;

/// The joints' driver.
#[derive(Clone)]
pub(crate) enum Rig {
    /// A glTF node hierarchy and one animation's channels.
    Gltf(GltfRig),
    /// Procedural bones (joint matrices = bone globals; the inverse bind is the identity since
    /// the bones are given in the rest pose's coordinates).
    Bones {
        /// The bones.
        bones: Vec<Bone>,
        /// Their motion.
        pose: Pose,
    },
}

impl std::fmt::Debug for Rig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rig::Gltf(g) => f
                .debug_struct("Gltf")
                .field("nodes", &g.nodes.len())
                .field("joints", &g.joints.len())
                .field("channels", &g.channels.len())
                .finish(),
            Rig::Bones { bones, .. } => f.debug_struct("Bones").field("bones", bones).finish(),
        }
    }
}

/// A glTF node hierarchy, its joints and the channels of one animation.
#[derive(Clone, Debug)]
pub(crate) struct GltfRig {
    /// The nodes (parents and rest transforms).
    pub nodes: Vec<GltfNode>,
    /// The nodes, parents before children.
    pub order: Vec<usize>,
    /// The joints of every skin used, concatenated: `(node, inverse bind matrix)`.
    pub joints: Vec<(usize, DMat4)>,
    /// The chosen animation's channels.
    pub channels: Vec<Channel>,
}

impl GltfRig {
    /// The rig of `nodes` (a forest: checked by the reader), `joints` and `channels`.
    pub fn new(nodes: Vec<GltfNode>, joints: Vec<(usize, DMat4)>, channels: Vec<Channel>) -> Self {
        let depth = |mut n: usize| {
            let mut d = 0usize;
            while let Some(p) = nodes[n].parent {
                d += 1;
                n = p;
                if d > nodes.len() {
                    break;
                }
            }
            d
        };
        let mut order: Vec<usize> = (0..nodes.len()).collect();
        order.sort_by_key(|&n| (depth(n), n));
        GltfRig {
            nodes,
            order,
            joints,
            channels,
        }
    }

    /// Every node's global matrix at `t`: rest transforms with the animated translation,
    /// rotation and scale in place, composed down the hierarchy.
    pub fn globals(&self, t: f64) -> Vec<DMat4> {
        let mut trs: Vec<Option<(DVec3, DQuat, DVec3)>> = vec![None; self.nodes.len()];
        for ch in &self.channels {
            let Some(node) = self.nodes.get(ch.node) else {
                continue;
            };
            let slot = trs[ch.node].get_or_insert_with(|| rest_trs(&node.rest));
            let (times, interp) = (&ch.times, ch.interpolation);
            match &ch.keys {
                Keys::Translation(v) => {
                    slot.0 = sample_vec3(interp, times, v, t).unwrap_or(slot.0);
                }
                Keys::Rotation(v) => {
                    slot.1 = sample_rotation(interp, times, v, t).unwrap_or(slot.1);
                }
                Keys::Scale(v) => slot.2 = sample_vec3(interp, times, v, t).unwrap_or(slot.2),
            }
        }
        let mut global = vec![DMat4::IDENTITY; self.nodes.len()];
        for &n in &self.order {
            let local = match trs[n] {
                Some((tr, r, s)) => DMat4::from_scale_rotation_translation(s, r, tr),
                None => self.nodes[n].rest.matrix(),
            };
            global[n] = match self.nodes[n].parent {
                Some(p) => global[p] * local,
                None => local,
            };
        }
        global
    }

    /// The joint matrices at `t`: `global(joint) * inverse_bind` (glTF 2.0 3.7.3.3).
    pub fn joint_matrices(&self, t: f64) -> Vec<DMat4> {
        let g = self.globals(t);
        self.joints
            .iter()
            .map(|&(node, ibm)| g.get(node).copied().unwrap_or(DMat4::IDENTITY) * ibm)
            .collect()
    }

    /// The end of the last key of any channel.
    pub fn duration(&self) -> f64 {
        self.channels
            .iter()
            .filter_map(|c| c.times.last().copied())
            .fold(0.0, f64::max)
    }
}

/// A rest transform as translation, rotation, scale (a matrix decomposed: the spec forbids
/// animating a node given by a matrix, this reads such a file anyway).
fn rest_trs(rest: &RestTransform) -> (DVec3, DQuat, DVec3) {
    match *rest {
        RestTransform::Trs {
            translation,
            rotation,
            scale,
        } => (translation, rotation, scale),
        RestTransform::Matrix(m) => {
            let (s, r, t) = m.to_scale_rotation_translation();
            (t, r, s)
        }
    }
}

impl Rig {
    /// The joint matrices at `t`.
    pub fn joint_matrices(&self, t: f64) -> Vec<DMat4> {
        match self {
            Rig::Gltf(g) => g.joint_matrices(t),
            Rig::Bones { bones, pose } => bone_matrices(bones, &pose(t)),
        }
    }
}

/// Each bone's global matrix: `G_parent * T(head) * M * T(-head)` with `M` its motion.
pub(crate) fn bone_matrices(bones: &[Bone], motion: &[Rigid]) -> Vec<DMat4> {
    let mut g: Vec<DMat4> = Vec::with_capacity(bones.len());
    for (b, bone) in bones.iter().enumerate() {
        let m = motion.get(b).copied().unwrap_or(Rigid::IDENTITY).matrix();
        let local = DMat4::from_translation(bone.head) * m * DMat4::from_translation(-bone.head);
        let parent = bone.parent.and_then(|p| g.get(p).copied());
        g.push(match parent {
            Some(p) => p * local,
            None => local,
        });
    }
    g
}
