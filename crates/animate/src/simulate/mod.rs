//! Rigid CVT cells in a physics engine (thesis 6.2.6): every tracked template cell a
//! homogeneous rigid body of the `rapier3d-f64` engine (the thesis used Bullet), pulled towards
//! its acquired pose by the kinematic recall force of eq. 6.10 until an effect releases it.
//!
//! - [`body`]: a cell's mass, centre and inertia tensor from the clipper's exact moments, and
//!   its convex collider.
//! - [`acquired`]: the tracked poses resampled to the simulation's times (eq. 6.10's
//!   `x^a(t)`, `R^a(t)`): position interpolation and quaternion slerp.
//! - [`recall`]: the recall force and its rotational analogue, with gains chosen for
//!   stability at the time step.
//! - [`effects`]: when a cell is released: erosion (by depth), rupture (by recall force),
//!   heat diffusion on the cell graph.
//! - [`ghosts`]: time persistence, slowing and eroding copies of the shape.
//! - [`measure`]: numbers that check a simulation (following, the ground, release orders).
//! - [`morph`]: cells of one sequence morphing into another's.
//! - [`run`]: one effect's simulation from start to end, every cell's pose recorded.
//! - [`world`]: the simulation: cells, ground plane, gravity, contacts, release.

pub mod acquired;
pub mod body;
pub mod effects;
pub mod ghosts;
pub mod measure;
pub mod morph;
pub mod recall;
pub mod run;
pub mod world;

pub use acquired::{Acquired, CellTarget};
pub use body::{bodies, CellBody};
pub use effects::{ruptured, Erosion, Heat};
pub use ghosts::{ghosts, Ghost, Persistence};
pub use morph::{
    match_cells, morph_frames, morph_shapes, MorphError, MorphSchedule, MorphShape, MorphSide,
};
pub use recall::RecallGains;
pub use run::{run, Effect, Recording, Scene};
pub use world::{
    cell_scale, EngineTimes, Pendulum, SimError, SimOptions, Simulation, MARGIN, SOLVER_ITERATIONS,
};
