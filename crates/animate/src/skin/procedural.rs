//! Sequences of our own: a bending bar, and any closed mesh with procedural bones.

use super::merge::{normalized, Influence};
use super::rig::{Bone, Pose, Rig};
use super::{SkinError, Skinned};
use crate::Rigid;
use geometry::TriMesh;
use glam::{DQuat, DVec3};
use std::sync::Arc;

/// The bar of [`Skinned::procedural_bar`]: a box along `x`, centred on the origin, bending at
/// its middle about the `z` axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BarSpec {
    /// Length along `x` (from `-length / 2` to `length / 2`).
    pub length: f64,
    /// Half the side of the square cross-section (in `y` and `z`).
    pub half_width: f64,
    /// Rings of vertices along the length, minus one (at least 2; even puts a ring at the
    /// joint).
    pub segments: u32,
    /// The largest joint angle (radians), reached at half the duration.
    pub max_angle: f64,
    /// The motion's length in seconds.
    pub duration: f64,
}

impl Default for BarSpec {
    /// A 4 x 0.5 x 0.5 bar, 16 segments, bending to 60 degrees and back in one second.
    fn default() -> Self {
        BarSpec {
            length: 4.0,
            half_width: 0.25,
            segments: 16,
            max_angle: std::f64::consts::FRAC_PI_3,
            duration: 1.0,
        }
    }
}

/// The bar's joint angle at `t`: `max_angle * sin²(pi t / duration)` (0 at both ends, the
/// largest at half the duration), `t` clamped to `[0, duration]`.
pub fn bar_joint_angle(spec: &BarSpec, t: f64) -> f64 {
    if spec.duration <= 0.0 || t.is_nan() {
        return 0.0;
    }
    let s = (std::f64::consts::PI * t.clamp(0.0, spec.duration) / spec.duration).sin();
    spec.max_angle * s * s
}

/// The box bar's closed mesh: rings of `4 * per_side` vertices around the square section at
/// `segments + 1` stations along `x`, quads between them, fans closing the ends.
fn bar_mesh(spec: &BarSpec, per_side: u32) -> TriMesh {
    let (l, w, n, m) = (spec.length, spec.half_width, spec.segments, per_side);
    let ring_len = 4 * m;
    let corner = [(-w, -w), (w, -w), (w, w), (-w, w)];
    let ring_point = |k: u32| {
        let (side, step) = ((k / m) as usize, f64::from(k % m) / f64::from(m));
        let (a, b) = (corner[side], corner[(side + 1) % 4]);
        (a.0 + (b.0 - a.0) * step, a.1 + (b.1 - a.1) * step)
    };
    let mut vertices = Vec::new();
    for i in 0..=n {
        let x = -l / 2.0 + l * f64::from(i) / f64::from(n);
        vertices.extend((0..ring_len).map(|k| {
            let (y, z) = ring_point(k);
            DVec3::new(x, y, z)
        }));
    }
    let at = |i: u32, k: u32| i * ring_len + k % ring_len;
    let mut triangles = Vec::new();
    for i in 0..n {
        for k in 0..ring_len {
            let (a, b, c, d) = (at(i, k), at(i, k + 1), at(i + 1, k + 1), at(i + 1, k));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    let c0 = vertices.len() as u32;
    vertices.push(DVec3::new(-l / 2.0, 0.0, 0.0));
    vertices.push(DVec3::new(l / 2.0, 0.0, 0.0));
    for k in 0..ring_len {
        triangles.push([c0, at(0, k + 1), at(0, k)]);
        triangles.push([c0 + 1, at(n, k), at(n, k + 1)]);
    }
    TriMesh {
        vertices,
        triangles,
    }
}

/// The distance from `p` to the segment `[a, b]`.
fn segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let s = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).length()
}

/// The power of the inverse-distance weights of [`Skinned::rigged`].
const WEIGHT_POWER: i32 = 4;

/// Weights by distance to the bones: `w_b ∝ (d_b + eps)^-4`, `eps` a thousandth of the
/// mesh's bounding-box diagonal, normalized (every bone kept: smooth in the position).
fn distance_weights(p: DVec3, bones: &[Bone], eps: f64) -> Influence {
    normalized(bones.iter().enumerate().map(|(b, bone)| {
        let d = segment_distance(p, bone.head, bone.tail) + eps;
        (b as u32, d.powi(-WEIGHT_POWER))
    }))
}

impl Skinned {
    /// A box bar of two bones (see [`BarSpec`]): the first, from the bar's left end to its
    /// middle, still; the second, from the middle to the right end, turning about `z` at the
    /// middle by [`bar_joint_angle`]. Weights by distance to the bones, as
    /// [`Skinned::rigged`]; the animation is named `bend`.
    ///
    /// Errors: [`SkinError::Rig`] for a non-positive or non-finite size, fewer than 2 segments
    /// or a negative duration.
    pub fn procedural_bar(spec: BarSpec) -> Result<Skinned, SkinError> {
        let ok = |x: f64| x.is_finite() && x > 0.0;
        if !(ok(spec.length)
            && ok(spec.half_width)
            && spec.segments >= 2
            && spec.max_angle.is_finite())
        {
            return Err(SkinError::Rig {
                what: format!("bar {spec:?}: sizes must be positive, segments at least 2"),
            });
        }
        let mesh = bar_mesh(&spec, 2);
        let h = spec.length / 2.0;
        let bones = vec![
            Bone {
                parent: None,
                head: DVec3::new(-h, 0.0, 0.0),
                tail: DVec3::ZERO,
            },
            Bone {
                parent: Some(0),
                head: DVec3::ZERO,
                tail: DVec3::new(h, 0.0, 0.0),
            },
        ];
        let pose: Pose = Arc::new(move |t| {
            let a = bar_joint_angle(&spec, t);
            vec![
                Rigid::IDENTITY,
                Rigid::new(DQuat::from_rotation_z(a), DVec3::ZERO),
            ]
        });
        Skinned::rigged(mesh, bones, "bend", spec.duration, pose)
    }

    /// Any closed mesh (in its rest pose) with procedural `bones` and their motion `pose` over
    /// `duration` seconds, as one animation named `name`. Each vertex is influenced by every
    /// bone with the weight `(d + eps)^-4`, normalized, `d` the distance from the vertex to the
    /// bone's segment and `eps` a thousandth of the bounding-box diagonal: smooth in the
    /// position, rigid near a bone and blended across a joint over about the mesh's
    /// thickness there. The joint matrices are the bones' global motions (rest pose
    /// coordinates: the inverse bind matrices are the identity).
    ///
    /// Errors: [`SkinError::Rig`] (no bone, a parent not before its child, a coordinate not
    /// finite, a negative duration), [`SkinError::MergedMesh`] (a mesh that does not bound a
    /// volume).
    pub fn rigged(
        mesh: TriMesh,
        bones: Vec<Bone>,
        name: &str,
        duration: f64,
        pose: Pose,
    ) -> Result<Skinned, SkinError> {
        check_bones(&bones, duration)?;
        let (lo, hi) = mesh.bbox();
        let eps = 1e-3 * (hi - lo).length().max(f64::MIN_POSITIVE);
        let influences: Vec<Influence> = mesh
            .vertices
            .iter()
            .map(|&p| distance_weights(p, &bones, eps))
            .collect();
        Skinned::assemble(
            None,
            (mesh.vertices, influences, mesh.triangles),
            Rig::Bones { bones, pose },
            vec![name.to_string()],
            duration,
        )
    }
}

impl Skinned {
    /// Any closed mesh bending in its middle: two bones along the longest axis of its bounding
    /// box, through the box's centre line (the first from the box's face to the centre, the
    /// second from the centre on), the second turning about the centre by
    /// `max_angle * sin²(pi t / duration)` about an axis across (`z`, or `x` when `z` is the
    /// longest), weights as [`Skinned::rigged`]; the animation is named `bend`. An elongated
    /// mesh suits it (`spot.obj` and `homer.obj` of the shared models stay embedded bent by 30
    /// degrees).
    ///
    /// Errors: as [`Skinned::rigged`].
    pub fn bending(mesh: TriMesh, max_angle: f64, duration: f64) -> Result<Skinned, SkinError> {
        let (lo, hi) = mesh.bbox();
        let size = hi - lo;
        let axis = if size.x >= size.y && size.x >= size.z {
            DVec3::X
        } else if size.y >= size.z {
            DVec3::Y
        } else {
            DVec3::Z
        };
        let turn = if axis == DVec3::Z { DVec3::X } else { DVec3::Z };
        let c = (lo + hi) / 2.0;
        let half = axis * (size.dot(axis) / 2.0);
        let bones = vec![
            Bone {
                parent: None,
                head: c - half,
                tail: c,
            },
            Bone {
                parent: Some(0),
                head: c,
                tail: c + half,
            },
        ];
        let spec = BarSpec {
            max_angle,
            duration,
            ..BarSpec::default()
        };
        let pose: Pose = Arc::new(move |t: f64| {
            let a = bar_joint_angle(&spec, t);
            vec![
                Rigid::IDENTITY,
                Rigid::new(DQuat::from_axis_angle(turn, a), DVec3::ZERO),
            ]
        });
        Skinned::rigged(mesh, bones, "bend", duration, pose)
    }
}

/// The bones of [`Skinned::rigged`] can be used.
fn check_bones(bones: &[Bone], duration: f64) -> Result<(), SkinError> {
    let bad = |what: String| Err(SkinError::Rig { what });
    if bones.is_empty() {
        return bad("no bone".to_string());
    }
    if !(duration.is_finite() && duration >= 0.0) {
        return bad(format!(
            "duration {duration}: must be finite and non-negative"
        ));
    }
    for (b, bone) in bones.iter().enumerate() {
        if bone.parent.is_some_and(|p| p >= b) {
            return bad(format!(
                "bone {b}: parent {:?} must come before it",
                bone.parent
            ));
        }
        if !(bone.head.is_finite() && bone.tail.is_finite()) {
            return bad(format!("bone {b}: a coordinate is not finite"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bar_mesh_is_closed_and_outward_with_the_box_volume() {
        let spec = BarSpec::default();
        let (m, report) = geometry::mesh::validate(bar_mesh(&spec, 2)).unwrap();
        assert!(!report.flipped);
        let v = spec.length * (2.0 * spec.half_width).powi(2);
        assert!((m.volume() - v).abs() < 1e-12 * v, "{} vs {v}", m.volume());
    }

    #[test]
    fn weights_are_one_near_a_bone_and_half_at_the_joint() {
        let bones = [
            Bone {
                parent: None,
                head: DVec3::new(-2.0, 0.0, 0.0),
                tail: DVec3::ZERO,
            },
            Bone {
                parent: Some(0),
                head: DVec3::ZERO,
                tail: DVec3::new(2.0, 0.0, 0.0),
            },
        ];
        let w = distance_weights(DVec3::new(-1.8, 0.1, 0.0), &bones, 1e-3);
        assert!(w[0].1 > 0.999, "{w:?}");
        let w = distance_weights(DVec3::new(0.0, 0.25, 0.0), &bones, 1e-3);
        assert!((w[0].1 - 0.5).abs() < 1e-12, "{w:?}");
    }
}
