//! [`GridField`]: a scalar field tabulated on a regular grid, trilinearly interpolated.
//!
//! The grid has `nx * ny * nz` nodes `origin + (i, j, k) * spacing` (componentwise product),
//! values stored x-fastest: node `(i, j, k)` is `values[i + nx * (j + ny * k)]`. Between nodes
//! the field is the trilinear interpolant of the eight corners of the cell; its gradient is
//! the gradient of that interpolant (piecewise, discontinuous across cell faces).
//!
//! Outside the closed grid box the field is treated as *outside* the shape: the value there is
//! `max(max_value, min_spacing) + distance_to_the_box`, strictly positive (not continuous with
//! the interior values at the box faces; tabulate with a margin around the shape, as
//! [`GridField::sample`] of an [`Implicit`]'s own box plus a cell or two does, to keep the
//! zero level set away from the faces).

use crate::Implicit;
use glam::DVec3;
use rayon::prelude::*;
use std::fmt;

/// Why a [`GridField`] could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum GridError {
    /// An axis has fewer than 2 nodes (no cell to interpolate in).
    TooFewNodes {
        /// The axis (0 = x).
        axis: usize,
        /// Its number of nodes.
        nodes: usize,
    },
    /// `nx * ny * nz` overflows `usize`.
    TooLarge {
        /// The requested dimensions.
        dims: [usize; 3],
    },
    /// The number of values is not `nx * ny * nz`.
    WrongLength {
        /// `nx * ny * nz`.
        expected: usize,
        /// The number of values given.
        got: usize,
    },
    /// A spacing is not finite and positive.
    BadSpacing {
        /// The axis (0 = x).
        axis: usize,
        /// The spacing given.
        spacing: f64,
    },
    /// The origin (or a sampling box corner) is not finite.
    BadOrigin {
        /// The origin given.
        origin: DVec3,
    },
    /// The sampling box is empty or inverted on an axis (`hi <= lo`).
    EmptyBox {
        /// The axis (0 = x).
        axis: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A value is NaN or infinite.
    BadValue {
        /// Node `(i, j, k)`.
        node: [usize; 3],
        /// The value.
        value: f64,
    },
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const AXES: [&str; 3] = ["x", "y", "z"];
        let ax = |a: &usize| AXES.get(*a).copied().unwrap_or("?");
        match self {
            GridError::TooFewNodes { axis, nodes } => write!(
                f,
                "grid: {nodes} node(s) along {} (at least 2 are needed)",
                ax(axis)
            ),
            GridError::TooLarge { dims } => write!(
                f,
                "grid: {} x {} x {} nodes overflow the address space",
                dims[0], dims[1], dims[2]
            ),
            GridError::WrongLength { expected, got } => write!(
                f,
                "grid: {got} values given, nx * ny * nz = {expected} expected"
            ),
            GridError::BadSpacing { axis, spacing } => write!(
                f,
                "grid: spacing {spacing} along {} is not finite and positive",
                ax(axis)
            ),
            GridError::BadOrigin { origin } => write!(f, "grid: origin {origin} is not finite"),
            GridError::EmptyBox { axis, lo, hi } => write!(
                f,
                "grid: sampling box [{lo}, {hi}] along {} is empty",
                ax(axis)
            ),
            GridError::BadValue { node, value } => write!(
                f,
                "grid: value {value} at node ({}, {}, {}) is not finite",
                node[0], node[1], node[2]
            ),
        }
    }
}

impl std::error::Error for GridError {}

/// What [`GridField::keep_largest_solid`] changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SolidCleaning {
    /// Inside components (6-connected node sets with `value < 0`) before the cleaning.
    pub inside_components: usize,
    /// Nodes of the smaller inside components flipped to outside.
    pub nodes_to_outside: usize,
    /// Outside components not touching the grid's boundary (cavities), filled.
    pub cavities: usize,
    /// Nodes of the cavities flipped to inside.
    pub nodes_to_inside: usize,
}

/// A scalar field on a regular grid (see the [module docs](self)): trilinear interpolation,
/// the interpolant's gradient, positive outside the grid box.
#[derive(Clone, Debug, PartialEq)]
pub struct GridField {
    origin: DVec3,
    spacing: DVec3,
    dims: [usize; 3],
    values: Vec<f64>,
    /// `max(max value, min spacing)`: the base of the value outside the box.
    outside: f64,
}

impl GridField {
    /// A grid with nodes `origin + (i, j, k) * spacing`, `dims = [nx, ny, nz]` (each at least
    /// 2) and `values` x-fastest (`values[i + nx * (j + ny * k)]`, `nx * ny * nz` of them, all
    /// finite).
    pub fn new(
        origin: DVec3,
        spacing: DVec3,
        dims: [usize; 3],
        values: Vec<f64>,
    ) -> Result<GridField, GridError> {
        if !origin.is_finite() {
            return Err(GridError::BadOrigin { origin });
        }
        for axis in 0..3 {
            let s = spacing[axis];
            if !(s.is_finite() && s > 0.0) {
                return Err(GridError::BadSpacing { axis, spacing: s });
            }
        }
        let expected = node_count(dims)?;
        if values.len() != expected {
            return Err(GridError::WrongLength {
                expected,
                got: values.len(),
            });
        }
        let mut max = f64::NEG_INFINITY;
        for (n, &v) in values.iter().enumerate() {
            if !v.is_finite() {
                let node = [
                    n % dims[0],
                    (n / dims[0]) % dims[1],
                    n / (dims[0] * dims[1]),
                ];
                return Err(GridError::BadValue { node, value: v });
            }
            max = max.max(v);
        }
        let outside = max.max(spacing.min_element());
        Ok(GridField {
            origin,
            spacing,
            dims,
            values,
            outside,
        })
    }

    /// Tabulates `f` on the grid of `dims` nodes spanning the box `[lo, hi]` (corners
    /// included: spacing `(hi - lo) / (dims - 1)`), evaluating in parallel.
    ///
    /// Errors: non-finite corners, an empty box, fewer than 2 nodes on an axis, or a
    /// non-finite value of `f` (naming the node).
    pub fn sample(
        f: &dyn Implicit,
        lo: DVec3,
        hi: DVec3,
        dims: [usize; 3],
    ) -> Result<GridField, GridError> {
        for corner in [lo, hi] {
            if !corner.is_finite() {
                return Err(GridError::BadOrigin { origin: corner });
            }
        }
        for axis in 0..3 {
            // finite (checked above): no NaN
            if hi[axis] <= lo[axis] {
                return Err(GridError::EmptyBox {
                    axis,
                    lo: lo[axis],
                    hi: hi[axis],
                });
            }
        }
        let n = node_count(dims)?;
        let steps = DVec3::new(
            (dims[0] - 1) as f64,
            (dims[1] - 1) as f64,
            (dims[2] - 1) as f64,
        );
        let spacing = (hi - lo) / steps;
        let [nx, ny, _] = dims;
        let values: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|m| {
                let (i, j, k) = (m % nx, (m / nx) % ny, m / (nx * ny));
                f.value(lo + DVec3::new(i as f64, j as f64, k as f64) * spacing)
            })
            .collect();
        GridField::new(lo, spacing, dims, values)
    }

    /// The position of node `(0, 0, 0)`.
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The node spacing per axis.
    pub fn spacing(&self) -> DVec3 {
        self.spacing
    }

    /// Nodes per axis `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The values, x-fastest.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The value at node `(i, j, k)`; `None` out of range.
    pub fn node_value(&self, i: usize, j: usize, k: usize) -> Option<f64> {
        let [nx, ny, nz] = self.dims;
        if i < nx && j < ny && k < nz {
            self.values.get(i + nx * (j + ny * k)).copied()
        } else {
            None
        }
    }

    /// The upper corner of the grid box (the last node).
    pub fn upper(&self) -> DVec3 {
        let steps = DVec3::new(
            (self.dims[0] - 1) as f64,
            (self.dims[1] - 1) as f64,
            (self.dims[2] - 1) as f64,
        );
        self.origin + steps * self.spacing
    }

    /// Cell of `p` and local coordinates in `[0, 1]^3`; `None` outside the closed box (or NaN).
    #[inline]
    fn locate(&self, p: DVec3) -> Option<([usize; 3], DVec3)> {
        let g = (p - self.origin) / self.spacing;
        let mut cell = [0usize; 3];
        let mut t = DVec3::ZERO;
        for a in 0..3 {
            let last = (self.dims[a] - 1) as f64;
            // false for NaN
            if !(g[a] >= 0.0 && g[a] <= last) {
                return None;
            }
            // cell index in 0..=dims-2 (the last node belongs to the last cell)
            let c = g[a].floor().min(last - 1.0);
            cell[a] = c as usize;
            t[a] = g[a] - c;
        }
        Some((cell, t))
    }

    /// The eight corner values of a cell, `c[dx + 2 dy + 4 dz]`.
    #[inline]
    fn corners(&self, [i, j, k]: [usize; 3]) -> [f64; 8] {
        let [nx, ny, _] = self.dims;
        let base = i + nx * (j + ny * k);
        let (sy, sz) = (nx, nx * ny);
        let v = &self.values;
        [
            v[base],
            v[base + 1],
            v[base + sy],
            v[base + sy + 1],
            v[base + sz],
            v[base + sz + 1],
            v[base + sz + sy],
            v[base + sz + sy + 1],
        ]
    }

    /// The field with its inside made one solid without cavities, on the nodes
    /// (6-connectivity): the nodes of every inside component (`value < 0`) but the largest are
    /// flipped to outside (`|value|`), then the nodes of every outside component that does not
    /// touch the grid's boundary are flipped to inside (`-|value|`, a zero to the smallest
    /// negative). For fields whose zero set
    /// has spurious small components (a point-cloud reconstruction away from its data), so
    /// that a tessellation of the field has the topology of the object. Node values keep
    /// their magnitude, so the interpolant stays continuous.
    pub fn keep_largest_solid(&self) -> (GridField, SolidCleaning) {
        let [nx, ny, nz] = self.dims;
        let n = self.values.len();
        let mut report = SolidCleaning::default();
        let mut values = self.values.clone();
        let (lab, sizes) = node_components(self.dims, |v| values[v] < 0.0);
        report.inside_components = sizes.len();
        if let Some(big) = (0..sizes.len()).max_by_key(|&c| sizes[c]) {
            for v in 0..n {
                if lab[v] != u32::MAX && lab[v] as usize != big {
                    values[v] = values[v].abs();
                    report.nodes_to_outside += 1;
                }
            }
        }
        let (lab, sizes) = node_components(self.dims, |v| values[v] >= 0.0);
        // outside components touching the grid's boundary stay outside
        let mut touches = vec![false; sizes.len()];
        for v in 0..n {
            let (i, j, k) = (v % nx, (v / nx) % ny, v / (nx * ny));
            let on_boundary =
                i == 0 || j == 0 || k == 0 || i + 1 == nx || j + 1 == ny || k + 1 == nz;
            if on_boundary && lab[v] != u32::MAX {
                touches[lab[v] as usize] = true;
            }
        }
        report.cavities = touches.iter().filter(|&&t| !t).count();
        for v in 0..n {
            if lab[v] != u32::MAX && !touches[lab[v] as usize] {
                // a zero node must end strictly inside (`-0.0 < 0.0` is false)
                values[v] = -values[v].abs().max(f64::MIN_POSITIVE);
                report.nodes_to_inside += 1;
            }
        }
        (
            GridField {
                values,
                ..self.clone()
            },
            report,
        )
    }
}

/// `nx * ny * nz`, checking each is at least 2 and the product does not overflow.
fn node_count(dims: [usize; 3]) -> Result<usize, GridError> {
    for (axis, &nodes) in dims.iter().enumerate() {
        if nodes < 2 {
            return Err(GridError::TooFewNodes { axis, nodes });
        }
    }
    dims[0]
        .checked_mul(dims[1])
        .and_then(|m| m.checked_mul(dims[2]))
        .ok_or(GridError::TooLarge { dims })
}

#[inline]
/// The 6-connected components of the nodes `v` (x-fastest indices of a `dims` grid) with
/// `member(v)`: a component label per node (`u32::MAX` for non-members) and the sizes.
fn node_components(dims: [usize; 3], member: impl Fn(usize) -> bool) -> (Vec<u32>, Vec<usize>) {
    let [nx, ny, nz] = dims;
    let n = nx * ny * nz;
    let mut lab = vec![u32::MAX; n];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for s in 0..n {
        if lab[s] != u32::MAX || !member(s) {
            continue;
        }
        let c = sizes.len() as u32;
        let mut size = 0usize;
        lab[s] = c;
        stack.push(s);
        while let Some(v) = stack.pop() {
            size += 1;
            let (i, j, k) = (v % nx, (v / nx) % ny, v / (nx * ny));
            let candidates = [
                (i > 0).then(|| v - 1),
                (i + 1 < nx).then(|| v + 1),
                (j > 0).then(|| v - nx),
                (j + 1 < ny).then(|| v + nx),
                (k > 0).then(|| v - nx * ny),
                (k + 1 < nz).then(|| v + nx * ny),
            ];
            for w in candidates.into_iter().flatten() {
                if lab[w] == u32::MAX && member(w) {
                    lab[w] = c;
                    stack.push(w);
                }
            }
        }
        sizes.push(size);
    }
    (lab, sizes)
}

fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

impl Implicit for GridField {
    /// The trilinear interpolant inside the closed grid box; outside,
    /// `max(max_value, min_spacing) + distance_to_box` (positive). NaN for a NaN `p`.
    fn value(&self, p: DVec3) -> f64 {
        match self.locate(p) {
            Some((cell, t)) => {
                let c = self.corners(cell);
                let x00 = lerp(c[0], c[1], t.x);
                let x10 = lerp(c[2], c[3], t.x);
                let x01 = lerp(c[4], c[5], t.x);
                let x11 = lerp(c[6], c[7], t.x);
                lerp(lerp(x00, x10, t.y), lerp(x01, x11, t.y), t.z)
            }
            None => {
                if p.is_nan() {
                    return f64::NAN;
                }
                let d2 = geometry::bvh::box_dist2(p, self.origin, self.upper());
                self.outside + d2.sqrt()
            }
        }
    }

    /// The gradient of the trilinear interpolant inside the closed box (on a cell face, that
    /// of the cell below); `None` outside.
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        let (cell, t) = self.locate(p)?;
        let c = self.corners(cell);
        // d/dx: differences along x, interpolated in y and z; likewise for y and z
        let dx = lerp(
            lerp(c[1] - c[0], c[3] - c[2], t.y),
            lerp(c[5] - c[4], c[7] - c[6], t.y),
            t.z,
        );
        let dy = lerp(
            lerp(c[2] - c[0], c[3] - c[1], t.x),
            lerp(c[6] - c[4], c[7] - c[5], t.x),
            t.z,
        );
        let dz = lerp(
            lerp(c[4] - c[0], c[5] - c[1], t.x),
            lerp(c[6] - c[2], c[7] - c[3], t.x),
            t.y,
        );
        Some(DVec3::new(dx, dy, dz) / self.spacing)
    }

    /// The grid box `(origin, upper)`.
    fn bbox(&self) -> (DVec3, DVec3) {
        (self.origin, self.upper())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keep_largest_solid_drops_islands_and_fills_cavities() {
        // a ball of radius 0.6 with a cavity of radius 0.15, and an island ball of radius
        // 0.12 at (0.85, 0.85, 0.85), on [-1, 1]^3
        let f = |p: DVec3| {
            let shell = (p.length() - 0.6).max(0.15 - p.length());
            let island = (p - DVec3::splat(0.85)).length() - 0.12;
            shell.min(island)
        };
        let n = 41;
        let h = 2.0 / (n - 1) as f64;
        let mut v = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    v.push(f(DVec3::new(i as f64, j as f64, k as f64) * h - DVec3::ONE));
                }
            }
        }
        let g = GridField::new(DVec3::splat(-1.0), DVec3::splat(h), [n; 3], v).unwrap();
        let (c, r) = g.keep_largest_solid();
        assert_eq!(r.inside_components, 2);
        assert_eq!(r.cavities, 1);
        assert!(r.nodes_to_outside > 0 && r.nodes_to_inside > 0);
        assert!(g.value(DVec3::splat(0.85)) < 0.0 && c.value(DVec3::splat(0.85)) > 0.0);
        assert!(g.value(DVec3::ZERO) > 0.0 && c.value(DVec3::ZERO) < 0.0);
        assert!(c.value(DVec3::new(0.4, 0.0, 0.0)) < 0.0);
        assert!(c.value(DVec3::new(0.0, 0.8, 0.0)) > 0.0);
        // already one solid: unchanged
        let (c2, r2) = c.keep_largest_solid();
        assert_eq!(r2.nodes_to_outside + r2.nodes_to_inside, 0);
        assert_eq!(c2, c);
    }

    #[test]
    fn constructor_errors() {
        let o = DVec3::ZERO;
        let s = DVec3::ONE;
        assert_eq!(
            GridField::new(o, s, [1, 2, 2], vec![0.0; 4]),
            Err(GridError::TooFewNodes { axis: 0, nodes: 1 })
        );
        assert_eq!(
            GridField::new(o, s, [2, 2, 2], vec![0.0; 7]),
            Err(GridError::WrongLength {
                expected: 8,
                got: 7
            })
        );
        assert!(matches!(
            GridField::new(o, DVec3::new(1.0, 0.0, 1.0), [2, 2, 2], vec![0.0; 8]),
            Err(GridError::BadSpacing { axis: 1, .. })
        ));
        let mut v = vec![0.0; 8];
        v[5] = f64::NAN;
        assert!(matches!(
            GridField::new(o, s, [2, 2, 2], v),
            Err(GridError::BadValue {
                node: [1, 0, 1],
                ..
            })
        ));
        assert!(matches!(
            GridField::new(o, s, [usize::MAX, 3, 3], vec![]),
            Err(GridError::TooLarge { .. })
        ));
        let e = GridField::new(o, s, [2, 2, 2], vec![0.0; 7]).unwrap_err();
        assert!(e.to_string().contains("8 expected"), "{e}");
    }

    #[test]
    fn outside_is_positive() {
        let g = GridField::new(DVec3::ZERO, DVec3::ONE, [2, 2, 2], vec![-1.0; 8]).unwrap();
        assert_eq!(g.value(DVec3::splat(0.5)), -1.0);
        assert!(g.value(DVec3::new(1.0 + 1e-12, 0.5, 0.5)) > 0.0);
        assert!(g.value(DVec3::splat(-5.0)) > 0.0);
        assert!(g.gradient(DVec3::splat(-5.0)).is_none());
        assert!(g.value(DVec3::new(f64::NAN, 0.0, 0.0)).is_nan());
    }
}
