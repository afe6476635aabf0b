//! The simulation: every cell a dynamic rigid body of `rapier3d-f64`, recalled towards its
//! acquired pose (eq. 6.10) until released; gravity, a ground plane, cell-cell and
//! cell-ground contacts (the engine's convex-convex narrow phase and its contact solver).

use super::acquired::CellTarget;
use super::body::CellBody;
use super::recall::RecallGains;
use crate::Rigid;
use glam::{DMat3, DQuat, DVec3};
use rapier3d_f64::prelude::{
    ColliderBuilder, ColliderHandle, Group, InteractionGroups, InteractionTestMode, PhysicsWorld,
    Pose, RigidBodyBuilder, RigidBodyHandle, SharedShape,
};
use std::fmt;

/// Why a simulation could not be set up.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// A bad parameter, named.
    Config(String),
    /// Cell `cell`'s vertices span no volume: the engine has no convex hull of them.
    Hull {
        /// The cell's index.
        cell: usize,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Config(m) => f.write_str(m),
            SimError::Hull { cell } => {
                write!(
                    f,
                    "cell {cell}: its vertices are flat, they have no convex hull"
                )
            }
        }
    }
}

impl std::error::Error for SimError {}

/// The scene and the integration.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// The time step (seconds).
    pub dt: f64,
    /// Gravity (length units per second²).
    pub gravity: DVec3,
    /// A ground plane: its height along `-gravity`'s direction (`None`: no ground).
    pub ground: Option<f64>,
    /// The recall's gains.
    pub gains: RecallGains,
    /// Contact friction coefficient.
    pub friction: f64,
    /// The scene's length scale, the typical cell size ([`cell_scale`]): the engine's
    /// tolerances (contact slop, prediction distance, sleep thresholds) are fractions of it
    /// (rapier's `length_unit`; its defaults are tuned for 1 m objects).
    pub length_unit: f64,
    /// The engine's solver substeps a step (rapier's `num_solver_iterations`).
    pub solver_iterations: usize,
    /// The colliders' rounding radius, a fraction of `length_unit` (0: the plain hull). A
    /// cell's collider is then its hull shrunk about the centroid so that every face moves in
    /// by at least the radius, rounded by the radius: it lies inside the cell, and contacts
    /// shallower than twice the radius are distances between the cores (GJK) rather than
    /// penetrations (EPA), the margin of Bullet's convex shapes (decision 0017).
    pub margin: f64,
}

/// The default solver substeps a step: rapier's default, 4 (decision 0017 measures 1, 2
/// and 4).
pub const SOLVER_ITERATIONS: usize = 4;

/// The default collider rounding, a fraction of the cell size (decision 0017 measures it).
pub const MARGIN: f64 = 0.05;

/// The typical size of `bodies`' cells: the mean over cells of the cube root of the volume
/// of their hulls' bounding boxes (about 1.3 times `(V / N)^(1/3)` for CVT cells); 1 for no
/// cells.
pub fn cell_scale(bodies: &[CellBody]) -> f64 {
    let sizes: Vec<f64> = bodies
        .iter()
        .filter_map(|b| {
            let lo = b.hull.iter().copied().reduce(DVec3::min)?;
            let hi = b.hull.iter().copied().reduce(DVec3::max)?;
            Some((hi - lo).element_product().cbrt())
        })
        .filter(|s| s.is_finite() && *s > 0.0)
        .collect();
    if sizes.is_empty() {
        1.0
    } else {
        sizes.iter().sum::<f64>() / sizes.len() as f64
    }
}

impl SimOptions {
    /// A step `dt` under `gravity` for cells of size `length_unit`: no ground, the default
    /// recall gains at `dt`, friction 0.5, [`SOLVER_ITERATIONS`].
    pub fn new(dt: f64, gravity: DVec3, length_unit: f64) -> SimOptions {
        SimOptions {
            dt,
            gravity,
            ground: None,
            gains: RecallGains::for_step(dt),
            friction: 0.5,
            length_unit,
            solver_iterations: SOLVER_ITERATIONS,
            margin: MARGIN,
        }
    }

    /// Checks the numbers (bad input, named).
    pub fn check(&self) -> Result<(), SimError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(SimError::Config(format!(
                "--dt {} is not a positive number",
                self.dt
            )));
        }
        if !self.gravity.is_finite() || self.ground.is_some_and(|g| !g.is_finite()) {
            return Err(SimError::Config("gravity and ground must be finite".into()));
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(SimError::Config(format!(
                "friction {} is negative",
                self.friction
            )));
        }
        if !(self.length_unit.is_finite() && self.length_unit > 0.0) {
            return Err(SimError::Config(format!(
                "the length unit {} is not a positive number",
                self.length_unit
            )));
        }
        if !(self.margin.is_finite() && (0.0..0.5).contains(&self.margin)) {
            return Err(SimError::Config(format!(
                "the collider margin {} is not in [0, 0.5)",
                self.margin
            )));
        }
        if self.solver_iterations == 0 {
            return Err(SimError::Config(
                "--solver-iterations must be at least 1".into(),
            ));
        }
        self.gains.check(self.dt).map_err(SimError::Config)
    }
}

/// Contact groups. Two held cells never touch: their relative motion is the tracking's, the
/// recall already imposes it, and the small overlaps of cells of different patches (each patch
/// moves rigidly, the gaps between patches open and close) would otherwise be resolved by
/// contact impulses fighting the recall. A released cell touches every cell and the
/// obstacles; held cells touch released ones and the obstacles.
const HELD: InteractionGroups = InteractionGroups::new(
    Group::GROUP_1,
    Group::GROUP_2.union(Group::GROUP_3),
    InteractionTestMode::And,
);
const RELEASED: InteractionGroups = InteractionGroups::new(
    Group::GROUP_2,
    Group::GROUP_1.union(Group::GROUP_2).union(Group::GROUP_3),
    InteractionTestMode::And,
);
const OBSTACLE: InteractionGroups = InteractionGroups::new(
    Group::GROUP_3,
    Group::GROUP_1.union(Group::GROUP_2).union(Group::GROUP_3),
    InteractionTestMode::And,
);

/// A heavy pendulum (thesis 6.2.7.1.1, Figure 6.8): a ball on a massless rod from `pivot`,
/// swinging in the vertical plane of `swing` as `θ(t) = amplitude · cos(2π t / period)`.
/// Moved kinematically: it is infinitely heavy, the cells it hits do not slow it.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Pendulum {
    /// The pivot.
    pub pivot: DVec3,
    /// The rod's length (pivot to the ball's centre).
    pub length: f64,
    /// The ball's radius.
    pub radius: f64,
    /// The horizontal direction of the swing (unit).
    pub swing: DVec3,
    /// The largest angle from the vertical (radians).
    pub amplitude: f64,
    /// Seconds of one swing there and back.
    pub period: f64,
}

impl Pendulum {
    /// The ball's centre at time `t` (`up`: unit, against gravity).
    pub fn centre(&self, t: f64, up: DVec3) -> DVec3 {
        let theta = self.amplitude * (std::f64::consts::TAU * t / self.period).cos();
        self.pivot + self.length * (theta.sin() * self.swing - theta.cos() * up)
    }
}

/// One simulated cell.
#[derive(Clone, Debug)]
struct SimCell {
    handle: RigidBodyHandle,
    collider: ColliderHandle,
    body: CellBody,
    released: bool,
    /// The magnitude of the last recall force (0 once released).
    recall: f64,
}

/// Rigid cells in one physics world.
pub struct Simulation {
    world: PhysicsWorld,
    cells: Vec<SimCell>,
    options: SimOptions,
    time: f64,
    pendulum: Option<(Pendulum, RigidBodyHandle)>,
}

impl Simulation {
    /// The cells `bodies`, each placed at its start pose `start[i]` (template to world) with
    /// the start velocities of `targets[i]`.
    pub fn new(
        bodies: Vec<CellBody>,
        start: &[Rigid],
        targets: &[CellTarget],
        options: SimOptions,
    ) -> Result<Simulation, SimError> {
        options.check()?;
        if start.len() != bodies.len() || targets.len() != bodies.len() {
            return Err(SimError::Config(format!(
                "{} cells, {} start poses, {} targets",
                bodies.len(),
                start.len(),
                targets.len()
            )));
        }
        let mut world = PhysicsWorld::new();
        world.gravity = options.gravity;
        world.integration_parameters.dt = options.dt;
        world.integration_parameters.length_unit = options.length_unit;
        world.integration_parameters.num_solver_iterations = options.solver_iterations;
        if let Some(h) = options.ground {
            add_ground(&mut world, &options, h);
        }
        let mut cells = Vec::with_capacity(bodies.len());
        for (i, body) in bodies.into_iter().enumerate() {
            let shape = collider_shape(&body, options.margin * options.length_unit)
                .ok_or(SimError::Hull { cell: i })?;
            let (handle, collider) = add_cell(
                &mut world,
                &body,
                shape,
                &start[i],
                &targets[i],
                options.friction,
            );
            cells.push(SimCell {
                handle,
                collider,
                body,
                released: false,
                recall: 0.0,
            });
        }
        Ok(Simulation {
            world,
            cells,
            options,
            time: 0.0,
            pendulum: None,
        })
    }

    /// Adds a pendulum (one; a second replaces the first's motion, not its body).
    pub fn add_pendulum(&mut self, p: Pendulum) -> Result<(), SimError> {
        let ok = [p.length, p.radius, p.period, p.amplitude]
            .iter()
            .all(|v| v.is_finite())
            && p.length > 0.0
            && p.radius > 0.0
            && p.period > 0.0
            && p.pivot.is_finite()
            && p.swing.is_normalized();
        if !ok {
            return Err(SimError::Config(format!("a pendulum of bad shape: {p:?}")));
        }
        let up = self.up();
        let body = RigidBodyBuilder::kinematic_position_based()
            .translation(p.centre(self.time, up))
            .build();
        let handle = self.world.bodies.insert(body);
        let collider = ColliderBuilder::ball(p.radius)
            .collision_groups(OBSTACLE)
            .build();
        self.world
            .colliders
            .insert_with_parent(collider, handle, &mut self.world.bodies);
        self.pendulum = Some((p, handle));
        Ok(())
    }

    /// The pendulum's centre now.
    pub fn pendulum_centre(&self) -> Option<DVec3> {
        let (_, h) = self.pendulum.as_ref()?;
        Some(self.world.bodies[*h].translation())
    }

    /// The unit vector against gravity (+Y without gravity).
    fn up(&self) -> DVec3 {
        (-self.options.gravity).try_normalize().unwrap_or(DVec3::Y)
    }

    /// Simulated seconds so far.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The number of cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether there are no cells.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// One time step: the recall force (with its weight's compensation, module docs of
    /// [`super::recall`]) and torque on every held cell towards `targets[i]` (its acquired
    /// pose at the step's start), then the engine's step (gravity, contacts).
    pub fn step(&mut self, targets: &[CellTarget]) {
        for (cell, target) in self.cells.iter_mut().zip(targets) {
            let Some(rb) = self.world.bodies.get_mut(cell.handle) else {
                continue;
            };
            rb.reset_forces(false);
            rb.reset_torques(false);
            if cell.released {
                continue;
            }
            let rot = *rb.rotation();
            // the centre of mass from the pose (the engine's world centre of mass is stale
            // before its first step)
            let centre = rb.translation() + rot * cell.body.centroid;
            let gains = &self.options.gains;
            // the recall holds the cell's weight and drives its acquired acceleration too:
            // without them a held cell sags g / ω₀² below its acquired pose (0.47 h for the
            // Fox's 5000 cells at dt = 1/120 s) and lags a / ω₀² behind it
            let feed = cell.body.mass * (target.acceleration - self.options.gravity);
            let force = gains.force(cell.body.mass, target, centre, rb.linvel()) + feed;
            let inertia = world_inertia(&cell.body.inertia, rot);
            let torque = self
                .options
                .gains
                .torque(&inertia, target, rot, rb.angvel());
            // the spring's part: the damper's jumps at every tracked frame, where the
            // piecewise-linear resampling changes the acquired velocity
            let stiffness = cell.body.mass * gains.omega * gains.omega;
            cell.recall = stiffness * (target.position - centre).length();
            rb.add_force(force, true);
            rb.add_torque(torque, true);
        }
        if let Some((p, h)) = &self.pendulum {
            let next = p.centre(self.time + self.options.dt, self.up());
            if let Some(rb) = self.world.bodies.get_mut(*h) {
                rb.set_next_kinematic_translation(next);
            }
        }
        self.world.step();
        self.time += self.options.dt;
    }

    /// Releases cell `i` from its recall force (an effect's decision); it then moves under
    /// gravity and contacts only.
    pub fn release(&mut self, i: usize) {
        if let Some(c) = self.cells.get_mut(i) {
            c.released = true;
            c.recall = 0.0;
            if let Some(collider) = self.world.colliders.get_mut(c.collider) {
                collider.set_collision_groups(RELEASED);
            }
        }
    }

    /// Whether cell `i` is released.
    pub fn released(&self, i: usize) -> bool {
        self.cells.get(i).is_some_and(|c| c.released)
    }

    /// The magnitude of the spring part `k |x^a - x|` of the last step's recall force on cell
    /// `i` (0 once released): what a collision raises (the damper part also jumps where the
    /// acquired velocity changes at a tracked frame).
    pub fn recall_force(&self, i: usize) -> f64 {
        self.cells.get(i).map_or(0.0, |c| c.recall)
    }

    /// The mass of cell `i`.
    pub fn mass(&self, i: usize) -> f64 {
        self.cells[i].body.mass
    }

    /// The scene's options.
    pub fn options(&self) -> &SimOptions {
        &self.options
    }

    /// The pose of cell `i`, template to world.
    pub fn pose(&self, i: usize) -> Rigid {
        let rb = &self.world.bodies[self.cells[i].handle];
        let p = rb.position();
        Rigid::new(p.rotation, p.translation)
    }

    /// Turns the engine's stage timers on or off (they cost a little: off by default).
    pub fn count_engine(&mut self, on: bool) {
        let counters = &mut self.world.physics_pipeline.counters;
        if on {
            counters.enable();
        } else {
            counters.disable();
        }
    }

    /// Where the engine's last step went ([`EngineTimes`]).
    pub fn engine_times(&self) -> EngineTimes {
        let c = &self.world.physics_pipeline.counters;
        EngineTimes {
            step: c.step_time.time_ms(),
            broad_phase: c.cd.broad_phase_time.time_ms() + c.cd.final_broad_phase_time.time_ms(),
            narrow_phase: c.cd.narrow_phase_time.time_ms(),
            islands: c.stages.island_construction_time.time_ms(),
            solver: c.stages.solver_time.time_ms(),
            contact_pairs: c.cd.ncontact_pairs,
        }
    }

    /// The centre of mass of cell `i` and its velocity.
    pub fn motion(&self, i: usize) -> (DVec3, DVec3) {
        let rb = &self.world.bodies[self.cells[i].handle];
        (self.pose(i).apply(self.cells[i].body.centroid), rb.linvel())
    }
}

/// Where the engine's last step went, in milliseconds (rapier's counters; zeros until
/// [`Simulation::count_engine`] turns them on).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct EngineTimes {
    /// The whole step.
    pub step: f64,
    /// The broad phase (bounding-volume pairs).
    pub broad_phase: f64,
    /// The narrow phase (contact manifolds of the convex pairs).
    pub narrow_phase: f64,
    /// Island construction (and sleeping).
    pub islands: f64,
    /// The contact solver (assembly, resolution, integration).
    pub solver: f64,
    /// Contact pairs with at least one contact.
    pub contact_pairs: usize,
}

impl EngineTimes {
    /// Each field's median over `steps` (zeros for none).
    pub fn median(steps: &[EngineTimes]) -> EngineTimes {
        let med = |f: fn(&EngineTimes) -> f64| {
            let mut v: Vec<f64> = steps.iter().map(f).collect();
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied().unwrap_or(0.0)
        };
        EngineTimes {
            step: med(|e| e.step),
            broad_phase: med(|e| e.broad_phase),
            narrow_phase: med(|e| e.narrow_phase),
            islands: med(|e| e.islands),
            solver: med(|e| e.solver),
            contact_pairs: med(|e| e.contact_pairs as f64) as usize,
        }
    }
}

impl fmt::Display for EngineTimes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "step {:.1} ms: broad phase {:.1}, narrow phase {:.1}, islands {:.1}, solver {:.1}; {} contact pairs",
            self.step, self.broad_phase, self.narrow_phase, self.islands, self.solver, self.contact_pairs
        )
    }
}

/// `R I Rᵀ`: the inertia tensor in world axes.
fn world_inertia(inertia: &DMat3, rot: DQuat) -> DMat3 {
    let r = DMat3::from_quat(rot);
    r * *inertia * r.transpose()
}

/// The ground: a fixed slab whose top face is the plane at `height` along `-gravity`.
fn add_ground(world: &mut PhysicsWorld, options: &SimOptions, height: f64) -> ColliderHandle {
    let up = (-options.gravity).try_normalize().unwrap_or(DVec3::Y);
    let half = 1e4;
    let rot = DQuat::from_rotation_arc(DVec3::Y, up);
    let pose = Pose::from_parts(up * (height - half), rot);
    let body = world
        .bodies
        .insert(RigidBodyBuilder::fixed().pose(pose).build());
    let collider = ColliderBuilder::cuboid(half, half, half)
        .friction(options.friction)
        .collision_groups(OBSTACLE)
        .build();
    world
        .colliders
        .insert_with_parent(collider, body, &mut world.bodies)
}

/// A cell's collider: the convex hull of its vertices, or with `radius > 0` that hull
/// shrunk about the centroid by the factor `1 - radius / ρ` (`ρ`: the centroid's least
/// distance to a face plane, so every face moves in by at least `radius`) and rounded by
/// `radius`, which keeps it inside the cell. `radius` is capped at `ρ / 2`. `None` where the
/// vertices span no volume (decided exactly by [`geometry::hull::convex_hull`]).
fn collider_shape(body: &CellBody, radius: f64) -> Option<SharedShape> {
    let hull = geometry::hull::convex_hull(&body.hull).ok()?;
    if radius <= 0.0 {
        return SharedShape::convex_hull(&body.hull);
    }
    let c = body.centroid;
    let rho = hull
        .triangles
        .iter()
        .map(|t| {
            let [a, b, d] = t.map(|k| body.hull[k as usize]);
            let n = (b - a).cross(d - a).normalize_or_zero();
            (a - c).dot(n).abs()
        })
        .fold(f64::INFINITY, f64::min);
    if !(rho.is_finite() && rho > 0.0) {
        return SharedShape::convex_hull(&body.hull);
    }
    let r = radius.min(0.5 * rho);
    let s = 1.0 - r / rho;
    let core: Vec<DVec3> = body.hull.iter().map(|&v| c + s * (v - c)).collect();
    SharedShape::round_convex_hull(&core, r)
}

/// One cell as a dynamic body: pose `start`, its exact mass properties, `shape` as the
/// collider (of density 0: the exact moments are the body's).
fn add_cell(
    world: &mut PhysicsWorld,
    body: &CellBody,
    shape: SharedShape,
    start: &Rigid,
    target: &CellTarget,
    friction: f64,
) -> (RigidBodyHandle, ColliderHandle) {
    let props = rapier3d_f64::prelude::MassProperties::with_inertia_matrix(
        body.centroid,
        body.mass,
        body.inertia,
    );
    let collider = ColliderBuilder::new(shape)
        .density(0.0)
        .friction(friction)
        .collision_groups(HELD)
        .build();
    let rb = RigidBodyBuilder::dynamic()
        .pose(Pose::from_parts(start.trans, start.rot))
        .additional_mass_properties(props)
        .linvel(target.velocity)
        .angvel(target.angular_velocity)
        .can_sleep(true)
        .build();
    let handle = world.bodies.insert(rb);
    let collider = world
        .colliders
        .insert_with_parent(collider, handle, &mut world.bodies);
    (handle, collider)
}
