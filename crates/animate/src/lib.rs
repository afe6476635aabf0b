//! CVT-based shape animation (thesis 6.2.3-6.2.5): from a moving shape to a tracked,
//! temporally consistent set of rigid CVT cells.
//!
//! - [`skin`]: sequences whose truth is known: a skinned, animated glTF (or a mesh with
//!   procedural bones) evaluated at any time, its surface and the true path of any material
//!   point.
//! - [`decompose`]: each frame's own CVT, from a random start (thesis 6.2.4).
//! - [`patches`]: the template's cells grouped into patches by k-medoids on the cell adjacency
//!   graph (thesis 6.2.5.2, Figure 6.6).
//! - [`track`]: a rigid transform per patch per frame (eq. 6.2) by soft ICP (eqs. 6.3-6.4) under
//!   the pose prior of eqs. 6.5-6.9, solved by Gauss-Newton on sparse normal equations.
//! - [`simulate`]: every tracked cell a rigid body of a physics engine, recalled towards its
//!   tracked pose (eq. 6.10) until an effect releases it (thesis 6.2.6).
//! - [`rigid`]: the rigid transform shared by all of them.
//! - [`pipeline`]: all of it as `vcvt animate track` runs it: per-frame CVTs, the template and
//!   its patches, the tracking, and its errors against the truth.

pub mod decompose;
mod error;
pub mod patches;
pub mod pipeline;
pub mod rigid;
pub mod simulate;
pub mod skin;
pub mod track;

pub use error::AnimateError;
pub use rigid::Rigid;
