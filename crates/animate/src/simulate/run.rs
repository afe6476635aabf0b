//! One effect's simulation from start to end: the acquired poses drive the held cells, the
//! effect releases them, the engine moves them; every cell's pose is recorded at a frame rate.

use super::acquired::{Acquired, CellTarget};
use super::body::CellBody;
use super::effects::{ruptured, Erosion, Heat};
use super::world::{EngineTimes, Pendulum, SimError, SimOptions, Simulation};
use crate::Rigid;
use std::time::Instant;

/// What releases cells.
pub enum Effect {
    /// None: every cell follows its acquired pose throughout.
    Hold,
    /// Morphological erosion (by depth).
    Erosion(Erosion),
    /// Rupture under collisions: a pendulum swings through the shape; a cell is released when
    /// its recall force exceeds `threshold` times its weight.
    Rupture {
        /// The threshold, in weights.
        threshold: f64,
        /// The obstacle.
        pendulum: Pendulum,
    },
    /// Heat diffusion: released when hotter than `threshold`.
    Heat {
        /// The diffusion.
        heat: Heat,
        /// The release temperature.
        threshold: f64,
    },
}

/// A simulation's record.
#[derive(Clone, Debug)]
pub struct Recording {
    /// Recorded frames per second.
    pub fps: f64,
    /// Per recorded frame, every cell's pose (template to world); frame 0 is the start.
    pub poses: Vec<Vec<Rigid>>,
    /// When each cell was released (`None`: never).
    pub released_at: Vec<Option<f64>>,
    /// Steps run.
    pub steps: usize,
    /// Wall seconds of each step (the recall forces and the engine's step).
    pub step_times: Vec<f64>,
    /// Where the engine's time went, each step.
    pub engine_times: Vec<EngineTimes>,
}

/// The cells of one scene: bodies, patch of each, the acquired poses of the patches.
pub struct Scene<'a> {
    /// The cells' bodies.
    pub bodies: Vec<CellBody>,
    /// Each cell's patch.
    pub patch: Vec<usize>,
    /// The patches' tracked poses.
    pub acquired: &'a Acquired,
}

impl Scene<'_> {
    /// Every cell's acquired target for the step of `dt` from time `t`.
    fn targets(&self, t: f64, dt: f64) -> Vec<CellTarget> {
        self.bodies
            .iter()
            .zip(&self.patch)
            .map(|(b, &p)| self.acquired.step_target(p, b.centroid, t, dt))
            .collect()
    }
}

/// Runs `scene` from the acquired sequence's start for `duration` seconds under `effect`,
/// recording at `record_fps`.
pub fn run(
    scene: Scene<'_>,
    options: SimOptions,
    mut effect: Effect,
    duration: f64,
    record_fps: f64,
) -> Result<Recording, SimError> {
    if !(duration.is_finite() && duration >= 0.0 && record_fps.is_finite() && record_fps > 0.0) {
        return Err(SimError::Config(format!(
            "--duration {duration} and the recording rate {record_fps} must be positive"
        )));
    }
    let t0 = scene.acquired.start();
    let targets = scene.targets(t0, options.dt);
    let start: Vec<Rigid> = targets
        .iter()
        .zip(&scene.bodies)
        .map(|(t, b)| Rigid::new(t.rotation, t.position - t.rotation * b.centroid))
        .collect();
    let n = scene.bodies.len();
    let mut sim = Simulation::new(scene.bodies.clone(), &start, &targets, options)?;
    if let Effect::Rupture { pendulum, .. } = &effect {
        sim.add_pendulum(*pendulum)?;
    }
    let steps = (duration / options.dt).round() as usize;
    let every = (1.0 / (record_fps * options.dt)).round().max(1.0) as usize;
    let mut rec = Recording {
        fps: 1.0 / (every as f64 * options.dt),
        poses: vec![(0..n).map(|i| sim.pose(i)).collect()],
        released_at: vec![None; n],
        steps,
        step_times: Vec::with_capacity(steps),
        engine_times: Vec::with_capacity(steps),
    };
    sim.count_engine(true);
    for step in 0..steps {
        let t = t0 + step as f64 * options.dt;
        // the heat's O(n²) temperatures once a recorded frame, the other rules every step
        let check_heat = step % every == 0;
        for i in releases(&mut effect, &sim, t - t0, check_heat) {
            sim.release(i);
            rec.released_at[i] = Some(t - t0);
        }
        let targets = scene.targets(t, options.dt);
        let clock = Instant::now();
        sim.step(&targets);
        rec.step_times.push(clock.elapsed().as_secs_f64());
        rec.engine_times.push(sim.engine_times());
        if (step + 1) % every == 0 {
            rec.poses.push((0..n).map(|i| sim.pose(i)).collect());
        }
    }
    Ok(rec)
}

/// The held cells `effect` releases at time `t` (since the start); the heat only when
/// `check_heat`.
fn releases(effect: &mut Effect, sim: &Simulation, t: f64, check_heat: bool) -> Vec<usize> {
    let held = |i: usize| !sim.released(i);
    match effect {
        Effect::Hold => Vec::new(),
        Effect::Erosion(e) => e.due(t, |i| !held(i)),
        Effect::Rupture { threshold, .. } => {
            let g = sim.options().gravity.length();
            (0..sim.len())
                .filter(|&i| held(i) && ruptured(sim.recall_force(i), sim.mass(i), g, *threshold))
                .collect()
        }
        Effect::Heat { .. } if !check_heat => Vec::new(),
        Effect::Heat { heat, threshold } => heat
            .hot(t, *threshold)
            .into_iter()
            .filter(|&i| held(i))
            .collect(),
    }
}
