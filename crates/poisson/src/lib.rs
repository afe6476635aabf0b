//! Screened Poisson surface reconstruction (Kazhdan and Hoppe 2013, "Screened Poisson Surface
//! Reconstruction", ACM ToG 32(3); on Kazhdan, Bolitho and Hoppe 2006, "Poisson Surface
//! Reconstruction", SGP; the docs cite their sections by title), following Kazhdan's own
//! implementation as geogram ships it (`GEO::PoissonReconstruction`, PoissonRecon version 8 with
//! its defaults) wherever a choice changes the result; decision record 0020 lists where and why
//! this crate differs.
//!
//! From oriented samples it builds an adaptive octree over a cube 1.1 times the samples'
//! extent ([`tree`]), splats the (inward) normals into degree-2 B-splines at a depth chosen by
//! the sampling density, sets up the screened Poisson system (stiffness + screening at the
//! samples, divergence right-hand side; [`system`]), solves it coarse to fine with Gauss-Seidel
//! on each depth, and computes the iso-value as the weighted mean of the indicator function at
//! the samples' nodes ([`eval`]). The result is a [`geometry::Implicit`]:
//! `value(p) = iso - chi(p)`, negative inside.
//!
//! ```
//! use glam::DVec3;
//! use poisson::{PoissonParams, PoissonSurface};
//! use geometry::Implicit;
//! // A sphere of radius 1: points and outward normals.
//! let n = 2000;
//! let (pts, nrm): (Vec<DVec3>, Vec<DVec3>) = (0..n)
//!     .map(|i| {
//!         let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
//!         let a = i as f64 * 2.399963229728653;
//!         let r = (1.0 - z * z).sqrt();
//!         let p = DVec3::new(r * a.cos(), r * a.sin(), z);
//!         (p, p)
//!     })
//!     .unzip();
//! let params = PoissonParams { depth: 6, ..Default::default() };
//! let s = PoissonSurface::new(&pts, &nrm, &params).unwrap();
//! assert!(s.value(DVec3::ZERO) < 0.0 && s.value(DVec3::splat(0.9)) > 0.0);
//! ```

pub mod bspline;
pub mod eval;
mod grid;
pub mod levels;
pub mod system;
pub mod tree;

use geometry::Implicit;
use glam::DVec3;
use std::fmt;
use std::time::{Duration, Instant};

/// The largest octree depth accepted (the sparse node maps are dense over 8^3 blocks).
pub const MAX_DEPTH: u32 = 10;

/// The parameters, with the defaults of geogram's `PoissonReconstruction`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PoissonParams {
    /// Maximum octree depth (`2^depth` cells per axis at the finest level); 8.
    pub depth: u32,
    /// The screening weight, Kazhdan's "point weight" (the paper's alpha before its
    /// normalisation by the sample weights); 4.
    pub point_weight: f64,
    /// Samples per node of the adaptive splatting; 1.5.
    pub samples_per_node: f64,
    /// The ratio of the cube's edge to the samples' largest extent; 1.1.
    pub scale: f64,
    /// Gauss-Seidel sweeps per depth; 8.
    pub iterations: usize,
    /// The depth to which the octree is complete; 5.
    pub full_depth: u32,
}

impl Default for PoissonParams {
    fn default() -> Self {
        PoissonParams {
            depth: 8,
            point_weight: 4.0,
            samples_per_node: 1.5,
            scale: 1.1,
            iterations: 8,
            full_depth: 5,
        }
    }
}

/// Why a reconstruction was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum PoissonError {
    /// No samples.
    EmptyCloud,
    /// `points` and `normals` differ in length.
    LengthMismatch {
        /// Number of points.
        points: usize,
        /// Number of normals.
        normals: usize,
    },
    /// A coordinate of point `index` is NaN or infinite.
    NonFinitePoint {
        /// The sample.
        index: usize,
    },
    /// A component of normal `index` is NaN or infinite.
    NonFiniteNormal {
        /// The sample.
        index: usize,
    },
    /// Normal `index` has zero length.
    ZeroNormal {
        /// The sample.
        index: usize,
    },
    /// `depth` outside `1..=MAX_DEPTH`.
    DepthOutOfRange {
        /// The requested depth.
        depth: u32,
    },
    /// Every sample is at the same position (no extent to build a cube on).
    AllPointsCoincident,
    /// A parameter other than the depth is out of its range.
    InvalidParameter {
        /// Its name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

impl fmt::Display for PoissonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PoissonError::EmptyCloud => write!(f, "the point cloud is empty"),
            PoissonError::LengthMismatch { points, normals } => {
                write!(f, "{points} points but {normals} normals")
            }
            PoissonError::NonFinitePoint { index } => {
                write!(f, "point {index} has a non-finite coordinate")
            }
            PoissonError::NonFiniteNormal { index } => {
                write!(f, "normal {index} has a non-finite component")
            }
            PoissonError::ZeroNormal { index } => write!(f, "normal {index} has zero length"),
            PoissonError::DepthOutOfRange { depth } => {
                write!(f, "depth {depth} is outside 1..={MAX_DEPTH}")
            }
            PoissonError::AllPointsCoincident => write!(f, "all points coincide"),
            PoissonError::InvalidParameter { name, value } => {
                write!(f, "parameter {name} = {value} is out of range")
            }
        }
    }
}

impl std::error::Error for PoissonError {}

/// Wall-clock time of each phase of [`PoissonSurface::new`].
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Timings {
    /// Octree, density, splatting, clipping and neighbourhoods.
    pub tree: Duration,
    /// Divergence constraints across depths (each depth's own normals are gathered in the
    /// solve, over the neighbour lists it builds).
    pub divergence: Duration,
    /// The cascadic solve: per depth the neighbour lists, the same-depth divergence, the
    /// right-hand side from the coarser solution and the Gauss-Seidel sweeps.
    pub solve: Duration,
    /// Cumulative coefficients and the iso-value.
    pub iso: Duration,
}

impl Timings {
    /// The sum of the phases.
    pub fn total(&self) -> Duration {
        self.tree + self.divergence + self.solve + self.iso
    }
}

/// A screened Poisson reconstruction: the indicator function on its octree.
#[derive(Clone, Debug)]
pub struct PoissonSurface {
    origin: DVec3,
    scale: f64,
    levels: Vec<levels::Level>,
    field: eval::Field,
    iso: f64,
    params: PoissonParams,
    timings: Timings,
}

fn validate(points: &[DVec3], normals: &[DVec3], p: &PoissonParams) -> Result<(), PoissonError> {
    if !(1..=MAX_DEPTH).contains(&p.depth) {
        return Err(PoissonError::DepthOutOfRange { depth: p.depth });
    }
    let checks: [(&'static str, f64, bool); 4] = [
        (
            "point_weight",
            p.point_weight,
            p.point_weight >= 0.0 && p.point_weight.is_finite(),
        ),
        (
            "samples_per_node",
            p.samples_per_node,
            p.samples_per_node > 0.0 && p.samples_per_node.is_finite(),
        ),
        ("scale", p.scale, p.scale >= 1.0 && p.scale.is_finite()),
        ("iterations", p.iterations as f64, p.iterations >= 1),
    ];
    if let Some(&(name, value, _)) = checks.iter().find(|c| !c.2) {
        return Err(PoissonError::InvalidParameter { name, value });
    }
    if points.is_empty() {
        return Err(PoissonError::EmptyCloud);
    }
    if points.len() != normals.len() {
        return Err(PoissonError::LengthMismatch {
            points: points.len(),
            normals: normals.len(),
        });
    }
    for (index, (p, n)) in points.iter().zip(normals).enumerate() {
        if !p.is_finite() {
            return Err(PoissonError::NonFinitePoint { index });
        }
        if !n.is_finite() {
            return Err(PoissonError::NonFiniteNormal { index });
        }
        if n.length() == 0.0 {
            return Err(PoissonError::ZeroNormal { index });
        }
    }
    Ok(())
}

/// The cube of Kazhdan's `SetTree`: centred on the samples' bounding box, edge `scale` times
/// its largest extent.
fn cube(points: &[DVec3], scale: f64) -> Result<(DVec3, f64), PoissonError> {
    let (lo, hi) = points
        .iter()
        .fold((points[0], points[0]), |(a, b), p| (a.min(*p), b.max(*p)));
    let extent = (hi - lo).max_element();
    if extent <= 0.0 {
        return Err(PoissonError::AllPointsCoincident);
    }
    let edge = extent * scale;
    Ok(((hi + lo) / 2.0 - DVec3::splat(edge / 2.0), edge))
}

impl PoissonSurface {
    /// Reconstructs the surface of the oriented samples `points` / `normals` (normals point
    /// outward; their length is ignored).
    pub fn new(
        points: &[DVec3],
        normals: &[DVec3],
        params: &PoissonParams,
    ) -> Result<PoissonSurface, PoissonError> {
        validate(points, normals, params)?;
        let (origin, scale) = cube(points, params.scale)?;
        let t0 = Instant::now();
        let q: Vec<DVec3> = points.iter().map(|p| (*p - origin) / scale).collect();
        let (built, alpha) = build_tree(&q, normals, params);
        let levels = levels::finish(built, alpha);
        let t1 = Instant::now();
        let tables = bspline::Tables::new(levels.len() as u32 - 1);
        let b = system::divergence(&levels, &tables);
        let t2 = Instant::now();
        let x = system::solve(&levels, &tables, &b, params.iterations);
        let t3 = Instant::now();
        let mut met: Vec<Vec<f64>> = Vec::with_capacity(x.len());
        for d in 0..x.len() {
            let mut m = x[d].clone();
            if d >= 1 {
                levels::prolong(&levels[d - 1], &levels[d], &met[d - 1], &mut m);
            }
            met.push(m);
        }
        let field = eval::Field::new(&levels, &x, &met, params.full_depth.min(params.depth));
        let iso = field.iso_value(&levels);
        let t4 = Instant::now();
        Ok(PoissonSurface {
            origin,
            scale,
            levels,
            field,
            iso,
            params: *params,
            timings: Timings {
                tree: t1 - t0,
                divergence: t2 - t1,
                solve: t3 - t2,
                iso: t4 - t3,
            },
        })
    }

    /// The iso-value: `chi` on the reconstructed surface.
    pub fn iso_value(&self) -> f64 {
        self.iso
    }

    /// The requested maximum depth.
    pub fn depth(&self) -> u32 {
        self.params.depth
    }

    /// The deepest level that holds nodes (the adaptive splatting may stop above `depth`).
    pub fn finest_depth(&self) -> u32 {
        (0..self.levels.len())
            .rev()
            .find(|&d| !self.levels[d].keys.is_empty())
            .unwrap_or(0) as u32
    }

    /// The number of octree nodes (all depths), that is of basis functions.
    pub fn node_count(&self) -> usize {
        self.levels.iter().map(|l| l.len()).sum()
    }

    /// The nodes per depth.
    pub fn nodes_per_depth(&self) -> Vec<usize> {
        self.levels.iter().map(|l| l.len()).collect()
    }

    /// The centres of the nodes of depth `d` (world coordinates), in the solver's order.
    pub fn node_centres(&self, d: u32) -> Vec<DVec3> {
        let Some(l) = self.levels.get(d as usize) else {
            return Vec::new();
        };
        let w = self.scale / (1u64 << d) as f64;
        l.keys
            .iter()
            .map(|k| self.origin + w * (DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) + 0.5))
            .collect()
    }

    /// The phases' times.
    pub fn timings(&self) -> Timings {
        self.timings
    }

    /// The parameters used.
    pub fn params(&self) -> &PoissonParams {
        &self.params
    }

    /// The reconstruction cube: its lowest corner and its edge.
    pub fn cube(&self) -> (DVec3, f64) {
        (self.origin, self.scale)
    }

    /// The indicator function `chi` (about 1 inside, 0 outside) at `p`, inside the cube.
    pub fn indicator(&self, p: DVec3) -> f64 {
        let q = ((p - self.origin) / self.scale).clamp(DVec3::ZERO, DVec3::ONE);
        self.field.eval(&self.levels, q, false, false).0
    }

    /// [`Implicit::value`] on the `(n + 1)^3` nodes of the regular grid of `n` cells per axis
    /// over the cube, `x` fastest (the layout of `marching_cubes::Grid`), in parallel; with the
    /// grid's origin and spacing.
    pub fn sample_grid(&self, n: usize) -> (Vec<f64>, DVec3, f64) {
        use rayon::prelude::*;
        let m = n + 1;
        let h = self.scale / n as f64;
        let mut values = vec![0.0; m * m * m];
        values.par_chunks_mut(m).enumerate().for_each(|(row, out)| {
            let (y, z) = (row % m, row / m);
            for (x, v) in out.iter_mut().enumerate() {
                let p = self.origin + h * DVec3::new(x as f64, y as f64, z as f64);
                *v = self.value(p);
            }
        });
        (values, self.origin, h)
    }

    fn value_and_gradient(&self, p: DVec3, grad: bool) -> (f64, DVec3) {
        let u = (p - self.origin) / self.scale;
        let q = u.clamp(DVec3::ZERO, DVec3::ONE);
        let (chi, g) = self.field.eval(&self.levels, q, grad, false);
        let v = self.iso - chi;
        let outside = (u - q).length() * self.scale;
        if outside > 0.0 {
            // Outside the cube: positive, growing with the distance to it.
            return (v.max(0.0) + outside, (u - q).normalize_or_zero());
        }
        (v, -g / self.scale)
    }
}

/// Density estimate, splatting and screening samples, clipping and the overlap
/// neighbourhoods (Kazhdan's `SetTree` + `EnableMultigrid`); returns the tree and the screening
/// weight `alpha = point_weight * mean sample weight`.
fn build_tree(q: &[DVec3], normals: &[DVec3], params: &PoissonParams) -> (tree::Builder, f64) {
    let full = params.full_depth.min(params.depth);
    let mut b = tree::Builder::new(params.depth);
    b.set_full_depth(full);
    let density = tree::Density::new(q, params.samples_per_node);
    let mut weight_sum = 0.0;
    for (p, n) in q.iter().zip(normals) {
        // Kazhdan negates the normals: the field is the gradient of an indicator that is 1
        // inside.
        let n = -n.normalize();
        weight_sum += tree::splat_sample(&mut b, &density, *p, n);
        b.add_screening_point(*p);
    }
    let alpha = params.point_weight * weight_sum / q.len() as f64;
    let mut b = b.clipped(full);
    b.close_neighbourhoods();
    (b, alpha)
}

impl Implicit for PoissonSurface {
    fn value(&self, p: DVec3) -> f64 {
        self.value_and_gradient(p, false).0
    }

    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        Some(self.value_and_gradient(p, true).1)
    }

    fn bbox(&self) -> (DVec3, DVec3) {
        (self.origin, self.origin + DVec3::splat(self.scale))
    }
}
