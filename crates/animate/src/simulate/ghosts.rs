//! Time persistence (thesis 6.2.7.2, Figure 6.9): copies of the tracked shape spawned at
//! regular intervals, each a "ghost avatar" that slows down and erodes over its lifetime.
//!
//! A ghost spawned at `t_s` replays the acquired motion from `t_s` on a slowing clock: its
//! local time is `τ(t) = t_s + T (1 - e^{-(t - t_s)/T})` (speed `e^{-(t - t_s)/T}` times the
//! shape's, `T` the slowdown's time constant), so it comes to rest `T` seconds of motion after
//! its spawn. Its cells vanish outer first: cell `i` at `t_s + L · depth[i] / deepest` (`L` the
//! lifetime), the same depth order as the erosion (6.2.7.1.3). Ghosts are kinematic: no
//! contacts, nothing of the main shape's simulation changes.

use super::acquired::Acquired;
use super::body::CellBody;
use crate::Rigid;

/// The ghosts' schedule.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Persistence {
    /// Seconds between spawns (the first ghost one interval after the start).
    pub interval: f64,
    /// Seconds from a ghost's spawn to its last cell's vanishing.
    pub lifetime: f64,
    /// The slowdown's time constant `T` (seconds).
    pub slowdown: f64,
}

impl Persistence {
    /// Checks the numbers: the problem, named.
    pub fn check(&self) -> Result<(), String> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if ok(self.interval) && ok(self.lifetime) && ok(self.slowdown) {
            Ok(())
        } else {
            Err(format!(
                "persistence: interval {}, lifetime {} and slowdown {} must be positive",
                self.interval, self.lifetime, self.slowdown
            ))
        }
    }

    /// The ghost spawned at `spawn`'s local time at time `t` (`t >= spawn`).
    pub fn local_time(&self, spawn: f64, t: f64) -> f64 {
        let age = (t - spawn).max(0.0);
        spawn + self.slowdown * (1.0 - (-age / self.slowdown).exp())
    }
}

/// One ghost: its spawn time and, per recorded frame, each cell's pose and visibility.
#[derive(Clone, Debug)]
pub struct Ghost {
    /// Seconds since the start when it appeared.
    pub spawned: f64,
    /// Per recorded frame, every cell's pose (template to world).
    pub poses: Vec<Vec<Rigid>>,
    /// Per recorded frame, whether each cell is shown.
    pub visible: Vec<Vec<bool>>,
}

/// The ghosts of cells `bodies` (patch `patch[i]`, depth `depth[i]`) driven by `acquired`,
/// recorded at the `frames` times `k / fps` since the acquired start (spawned before the
/// last).
pub fn ghosts(
    bodies: &[CellBody],
    patch: &[usize],
    depth: &[f64],
    acquired: &Acquired,
    p: &Persistence,
    frames: usize,
    fps: f64,
) -> Result<Vec<Ghost>, String> {
    p.check()?;
    if bodies.len() != patch.len() || bodies.len() != depth.len() {
        return Err(format!(
            "persistence: {} cells, {} patches, {} depths",
            bodies.len(),
            patch.len(),
            depth.len()
        ));
    }
    let deepest = depth.iter().copied().fold(f64::MIN_POSITIVE, f64::max);
    if !(fps.is_finite() && fps > 0.0) {
        return Err(format!("persistence: {fps} frames a second"));
    }
    let duration = frames.saturating_sub(1) as f64 / fps;
    let spawns = (1..).map(|k| k as f64 * p.interval);
    Ok(spawns
        .take_while(|&s| s < duration)
        .map(|spawned| {
            let vanish: Vec<f64> = depth
                .iter()
                .map(|d| spawned + p.lifetime * d.max(0.0) / deepest)
                .collect();
            let mut ghost = Ghost {
                spawned,
                poses: Vec::with_capacity(frames),
                visible: Vec::with_capacity(frames),
            };
            for k in 0..frames {
                let t = k as f64 / fps;
                let local = acquired.start() + p.local_time(spawned, t.max(spawned));
                ghost.poses.push(poses_at(bodies, patch, acquired, local));
                ghost
                    .visible
                    .push(vanish.iter().map(|&v| t >= spawned && t < v).collect());
            }
            ghost
        })
        .collect())
}

/// Every cell's acquired pose at acquired time `t`, template to world.
fn poses_at(bodies: &[CellBody], patch: &[usize], acquired: &Acquired, t: f64) -> Vec<Rigid> {
    bodies
        .iter()
        .zip(patch)
        .map(|(b, &p)| {
            let target = acquired.target(p, b.centroid, t);
            Rigid::new(
                target.rotation,
                target.position - target.rotation * b.centroid,
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DMat3, DQuat, DVec3};

    fn body(c: DVec3) -> CellBody {
        CellBody {
            mass: 1.0,
            centroid: c,
            inertia: DMat3::IDENTITY,
            hull: vec![c],
        }
    }

    /// One patch translating along X at 1 unit a second for 2 s (frames at 10 fps).
    fn moving() -> Acquired {
        let frames = (0..=20)
            .map(|k| vec![Rigid::new(DQuat::IDENTITY, DVec3::X * (k as f64 / 10.0))])
            .collect();
        Acquired::new(0.0, 10.0, frames).unwrap()
    }

    #[test]
    fn a_ghost_slows_down_and_erodes_from_the_outside() {
        let bodies = [body(DVec3::ZERO), body(DVec3::Y)];
        let depth = [0.05, 1.0];
        let p = Persistence {
            interval: 0.5,
            lifetime: 1.0,
            slowdown: 0.3,
        };
        let g = ghosts(&bodies, &[0, 0], &depth, &moving(), &p, 21, 10.0).unwrap();
        // spawned at 0.5, 1.0, 1.5 (not at 2.0: the end)
        let spawned: Vec<f64> = g.iter().map(|g| g.spawned).collect();
        assert_eq!(spawned, vec![0.5, 1.0, 1.5]);
        let first = &g[0];
        let x = |k: usize| first.poses[k][0].apply(DVec3::ZERO).x;
        // at its spawn it is where the shape is; then it moves slower and slower
        assert!((x(5) - 0.5).abs() < 1e-12);
        let steps: Vec<f64> = (5..15).map(|k| x(k + 1) - x(k)).collect();
        assert!(steps.windows(2).all(|w| w[1] < w[0]), "{steps:?}");
        assert!(steps[0] < 0.1, "slower than the shape's 0.1 a frame");
        assert!(
            x(20) < 0.5 + 0.3 + 1e-12,
            "comes to rest within T: {}",
            x(20)
        );
        // hidden before its spawn, the outer cell vanishes first (0.5 + 0.05), the inner at 1.5
        assert_eq!(first.visible[4], vec![false, false]);
        assert_eq!(first.visible[5], vec![true, true]);
        assert_eq!(first.visible[6], vec![false, true]);
        assert_eq!(first.visible[14], vec![false, true]);
        assert_eq!(first.visible[15], vec![false, false]);
    }

    #[test]
    fn bad_schedules_are_named() {
        let p = Persistence {
            interval: 0.0,
            lifetime: 1.0,
            slowdown: 1.0,
        };
        let e = ghosts(&[], &[], &[], &moving(), &p, 11, 10.0).unwrap_err();
        assert!(e.contains("interval 0"), "{e}");
    }
}
