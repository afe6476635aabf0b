//! The acquired cell poses (thesis 6.2.6.2): the tracked poses, given at the capture's frame
//! times, resampled to any simulation time by position interpolation and quaternion slerp.

use crate::Rigid;
use glam::{DQuat, DVec3};

/// Where a cell should be at one time, and how fast it moves there.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CellTarget {
    /// `x^a(t)`: the acquired centre of mass.
    pub position: DVec3,
    /// `R^a(t)`: the acquired rotation (template to world).
    pub rotation: DQuat,
    /// `d/dt x^a`.
    pub velocity: DVec3,
    /// The angular velocity of `R^a` (world axes).
    pub angular_velocity: DVec3,
}

/// Tracked poses at the frame times `start + k / fps`, per frame per patch.
#[derive(Clone, Debug)]
pub struct Acquired {
    start: f64,
    fps: f64,
    frames: Vec<Vec<Rigid>>,
}

impl Acquired {
    /// The poses of frames `0..frames.len()` at times `start + k / fps`. `None` without
    /// frames, with frames of different patch counts, or a non-positive `fps`.
    pub fn new(start: f64, fps: f64, frames: Vec<Vec<Rigid>>) -> Option<Acquired> {
        let patches = frames.first()?.len();
        let ok = fps.is_finite() && fps > 0.0 && frames.iter().all(|f| f.len() == patches);
        ok.then_some(Acquired { start, fps, frames })
    }

    /// The time of the first frame.
    pub fn start(&self) -> f64 {
        self.start
    }

    /// The time of the last frame.
    pub fn end(&self) -> f64 {
        self.start + (self.frames.len() - 1) as f64 / self.fps
    }

    /// The target of a cell of template centre `centroid` in patch `patch` at time `t`
    /// (clamped to the captured span: before the first frame it rests at the first pose,
    /// after the last at the last). Between frames `k` and `k + 1`, at fraction `s`: the
    /// centre `lerp(T_k(c), T_{k+1}(c), s)` and the rotation `slerp(R_k, R_{k+1}, s)`, with
    /// the finite-difference velocities of that interval.
    pub fn target(&self, patch: usize, centroid: DVec3, t: f64) -> CellTarget {
        let last = self.frames.len() - 1;
        let u = ((t - self.start) * self.fps).clamp(0.0, last as f64);
        let k = (u.floor() as usize).min(last.saturating_sub(1));
        let s = u - k as f64;
        let a = self.frames[k][patch];
        let b = self.frames[(k + 1).min(last)][patch];
        let (pa, pb) = (a.apply(centroid), b.apply(centroid));
        let moving = last > 0 && (t - self.start) * self.fps < last as f64 && t >= self.start;
        let step = if moving { self.fps } else { 0.0 };
        let delta = (b.rot * a.rot.conjugate()).normalize();
        let (axis, angle) = shortest(delta).to_axis_angle();
        CellTarget {
            position: pa.lerp(pb, s),
            rotation: a.rot.slerp(b.rot, s).normalize(),
            velocity: (pb - pa) * step,
            angular_velocity: axis * angle * step,
        }
    }
}

/// `q` or `-q`, whichever has the non-negative real part (the rotation by at most π).
pub fn shortest(q: DQuat) -> DQuat {
    if q.w < 0.0 {
        -q
    } else {
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resampling_interpolates_and_differentiates() {
        let turn = DQuat::from_rotation_z(0.3);
        let frames = vec![
            vec![Rigid::IDENTITY],
            vec![Rigid::new(turn, DVec3::new(1.0, 0.0, 0.0))],
        ];
        let acq = Acquired::new(0.0, 10.0, frames).unwrap();
        let c = DVec3::new(0.0, 2.0, 0.0);
        let mid = acq.target(0, c, 0.05);
        let end = Rigid::new(turn, DVec3::X).apply(c);
        assert!((mid.position - c.lerp(end, 0.5)).length() < 1e-12);
        assert!(mid.rotation.angle_between(DQuat::from_rotation_z(0.15)) < 1e-12);
        assert!((mid.velocity - (end - c) * 10.0).length() < 1e-12);
        assert!((mid.angular_velocity - DVec3::Z * 3.0).length() < 1e-12);
        // clamped after the end: at rest at the last pose
        let after = acq.target(0, c, 1.0);
        assert!((after.position - end).length() < 1e-12);
        assert_eq!(after.velocity, DVec3::ZERO);
        assert!(Acquired::new(0.0, 0.0, vec![vec![Rigid::IDENTITY]]).is_none());
        assert!(Acquired::new(0.0, 1.0, vec![vec![Rigid::IDENTITY], vec![]]).is_none());
    }
}
