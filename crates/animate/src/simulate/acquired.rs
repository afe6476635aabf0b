//! The acquired cell poses (thesis 6.2.6.2): the tracked poses, given at the capture's frame
//! times, resampled to any simulation time by position interpolation and quaternion slerp.
//!
//! A cell's centre follows the Catmull-Rom spline through its frame positions (tangents the
//! central differences, zero at the first and the last frame: the sequence starts and ends at
//! rest, so the clamped pose before and after it continues the motion smoothly). Its velocity
//! is continuous and its acceleration finite, which the recall feeds forward: with the
//! piecewise-linear interpolation of an earlier version the acceleration was a train of
//! impulses at the frames, and a held cell lagged up to `a / ω₀²` behind the Fox's legs
//! (0.27 h, and rupture's spring part exceeded 5 weights with no contact).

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
    /// `d²/dt² x^a`.
    pub acceleration: DVec3,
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
    /// centre on the Catmull-Rom spline through `T_j(c)` (module docs) with its velocity and
    /// acceleration, and the rotation `slerp(R_k, R_{k+1}, s)` with that interval's angular
    /// velocity.
    pub fn target(&self, patch: usize, centroid: DVec3, t: f64) -> CellTarget {
        let last = self.frames.len() - 1;
        let u = ((t - self.start) * self.fps).clamp(0.0, last as f64);
        let k = (u.floor() as usize).min(last.saturating_sub(1));
        let s = u - k as f64;
        let a = self.frames[k][patch];
        let b = self.frames[(k + 1).min(last)][patch];
        let moving = last > 0 && (t - self.start) * self.fps < last as f64 && t >= self.start;
        let step = if moving { self.fps } else { 0.0 };
        let delta = (b.rot * a.rot.conjugate()).normalize();
        let (axis, angle) = shortest(delta).to_axis_angle();
        let (position, velocity, acceleration) = self.spline(patch, centroid, k, s);
        CellTarget {
            position,
            rotation: a.rot.slerp(b.rot, s).normalize(),
            velocity: velocity * step,
            angular_velocity: axis * angle * step,
            acceleration: acceleration * step * step,
        }
    }

    /// [`Acquired::target`] at `t` for a simulation step of `dt`, its acceleration the mean
    /// over the step, `(v^a(t + dt) - v^a(t)) / dt`: the force held over the step then
    /// changes the velocity by exactly the acquired change, where the acceleration at `t`
    /// alone lags a step behind each jump of the spline's acceleration at a frame (the spline
    /// is C1: its acceleration jumps there).
    pub fn step_target(&self, patch: usize, centroid: DVec3, t: f64, dt: f64) -> CellTarget {
        let mut now = self.target(patch, centroid, t);
        let next = self.target(patch, centroid, t + dt);
        if dt > 0.0 {
            now.acceleration = (next.velocity - now.velocity) / dt;
        }
        now
    }

    /// The Hermite segment from frame `k` to `k + 1` of the cell's centre at fraction `s`: its
    /// position and its first and second derivatives in `s` (per frame, per frame²).
    fn spline(&self, patch: usize, c: DVec3, k: usize, s: f64) -> (DVec3, DVec3, DVec3) {
        let last = self.frames.len() - 1;
        let x = |j: usize| self.frames[j.min(last)][patch].apply(c);
        let tangent = |j: usize| {
            if j == 0 || j >= last {
                DVec3::ZERO
            } else {
                (x(j + 1) - x(j - 1)) / 2.0
            }
        };
        let (x0, x1, m0, m1) = (x(k), x(k + 1), tangent(k), tangent(k + 1));
        let (s2, s3) = (s * s, s * s * s);
        let p = x0 * (2.0 * s3 - 3.0 * s2 + 1.0)
            + m0 * (s3 - 2.0 * s2 + s)
            + x1 * (3.0 * s2 - 2.0 * s3)
            + m1 * (s3 - s2);
        let v = x0 * (6.0 * s2 - 6.0 * s)
            + m0 * (3.0 * s2 - 4.0 * s + 1.0)
            + x1 * (6.0 * s - 6.0 * s2)
            + m1 * (3.0 * s2 - 2.0 * s);
        let a = x0 * (12.0 * s - 6.0)
            + m0 * (6.0 * s - 4.0)
            + x1 * (6.0 - 12.0 * s)
            + m1 * (6.0 * s - 2.0);
        (p, v, a)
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
        // two frames, both ends at rest: the smoothstep from c to end, fastest halfway
        assert!((mid.position - c.lerp(end, 0.5)).length() < 1e-12);
        assert!(mid.rotation.angle_between(DQuat::from_rotation_z(0.15)) < 1e-12);
        assert!((mid.velocity - (end - c) * 1.5 * 10.0).length() < 1e-12);
        assert!(mid.acceleration.length() < 1e-9);
        assert!((mid.angular_velocity - DVec3::Z * 3.0).length() < 1e-12);
        // clamped after the end: at rest at the last pose
        let after = acq.target(0, c, 1.0);
        assert!((after.position - end).length() < 1e-12);
        assert_eq!(after.velocity, DVec3::ZERO);
        assert!(Acquired::new(0.0, 0.0, vec![vec![Rigid::IDENTITY]]).is_none());
        // velocity and acceleration are the derivatives of the position (finite differences)
        let line: Vec<Vec<Rigid>> = (0..5)
            .map(|k| vec![Rigid::new(DQuat::IDENTITY, DVec3::X * (k * k) as f64)])
            .collect();
        let acq = Acquired::new(0.0, 10.0, line).unwrap();
        for t in [0.13, 0.21, 0.27] {
            let (e, here) = (1e-5, acq.target(0, c, t));
            let (lo, hi) = (acq.target(0, c, t - e), acq.target(0, c, t + e));
            let v = (hi.position - lo.position) / (2.0 * e);
            let a = (hi.velocity - lo.velocity) / (2.0 * e);
            assert!(
                (v - here.velocity).length() < 1e-4 * v.length().max(1.0),
                "{t}"
            );
            assert!(
                (a - here.acceleration).length() < 1e-3 * a.length().max(1.0),
                "{t}"
            );
        }
        assert!(Acquired::new(0.0, 1.0, vec![vec![Rigid::IDENTITY], vec![]]).is_none());
    }
}
