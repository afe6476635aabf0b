//! Voronoi cells of lattices: the space-filling rows of thesis Table 3.1 (cube, hexagonal
//! prism, rhombic dodecahedron, truncated octahedron) and the 2D square and hexagon (thesis
//! 3.3), computed by the clippers of this crate rather than typed in.
//!
//! [`lattice_cell`] places the lattice points `i a1 + j a2 + k a3` around the origin, clips their Voronoi tessellation by a larger box with [`crate::clip`], and returns
//! the cell of the site at the origin, which must be an interior cell (its Voronoi region
//! away from the box). Lattices are the most degenerate input there is: every Voronoi vertex
//! is shared by more than four cells, every site is co-spherical with many others; the exact
//! predicates and the symbolic perturbation of [`crate::clip3`] make the cell exact anyway.

use crate::clip2::{clip_voronoi_2d, Cell2, Clip2Error, Polygon};
use crate::mesh::TriMesh;
use crate::{clip, Cell, ClipError, ClipOptions};
use glam::{DVec2, DVec3};

pub use tessellation::{Lattice2, Lattice3};

/// Why a lattice cell could not be computed.
#[derive(Clone, Debug, PartialEq)]
pub enum LatticeError {
    /// A lattice parameter is not admissible.
    BadParameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// The 3D clipper failed.
    Clip(ClipError),
    /// The 2D clipper failed.
    Clip2(Clip2Error),
    /// The origin's cell met the bounding box: the lattice sample was too small (a bug here,
    /// reported rather than returned as a wrong cell).
    NotInterior,
}

impl std::fmt::Display for LatticeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LatticeError::BadParameter { name, problem } => write!(f, "{name}: {problem}"),
            LatticeError::Clip(e) => write!(f, "{e}"),
            LatticeError::Clip2(e) => write!(f, "{e}"),
            LatticeError::NotInterior => write!(f, "the origin's cell meets the bounding box"),
        }
    }
}

impl std::error::Error for LatticeError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LatticeError::Clip(e) => Some(e),
            LatticeError::Clip2(e) => Some(e),
            _ => None,
        }
    }
}

/// The Voronoi cell of the origin in the lattice `l`, clipped by [`crate::clip`] among the
/// 729 lattice points `i a1 + j a2 + k a3`, `|i|, |j|, |k| <= 4`, in their bounding box.
pub fn lattice_cell(l: Lattice3) -> Result<Cell, LatticeError> {
    if let Lattice3::HexagonalPrism { height } = l {
        if !(height.is_finite() && height > 0.0) {
            return Err(LatticeError::BadParameter {
                name: "height",
                problem: format!("{height} is not a positive finite length"),
            });
        }
    }
    let b = l.basis();
    // all points with coefficients in -K..=K: the origin's Voronoi neighbours in these
    // lattices have coefficients in -2..=2 for the bases above, so its cell is exact
    const K: i32 = 4;
    let mut sites = vec![DVec3::ZERO];
    let (mut lo, mut hi) = (DVec3::ZERO, DVec3::ZERO);
    for i in -K..=K {
        for j in -K..=K {
            for m in -K..=K {
                if (i, j, m) != (0, 0, 0) {
                    let p = b[0] * i as f64 + b[1] * j as f64 + b[2] * m as f64;
                    sites.push(p);
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
            }
        }
    }
    let margin = 0.5 * (hi - lo).max_element() / K as f64;
    let bx = TriMesh::cube(lo - margin, hi + margin);
    let c = clip(&bx, &sites, &ClipOptions::default()).map_err(LatticeError::Clip)?;
    let cell = c
        .cells
        .into_iter()
        .next()
        .ok_or(LatticeError::NotInterior)?;
    if cell.boundary {
        return Err(LatticeError::NotInterior);
    }
    Ok(cell)
}

/// The 2D analogue of [`lattice_cell`] with [`clip_voronoi_2d`].
pub fn lattice_cell_2d(l: Lattice2) -> Result<Cell2, LatticeError> {
    let b = l.basis();
    let reach = 4.0;
    let mut sites = vec![DVec2::ZERO];
    for i in -10i32..=10 {
        for j in -10i32..=10 {
            let p = b[0] * i as f64 + b[1] * j as f64;
            if (i, j) != (0, 0) && p.abs().max_element() <= reach {
                sites.push(p);
            }
        }
    }
    let sq = Polygon::try_square(2.0 * reach + 1.0).map_err(LatticeError::Clip2)?;
    let cells = clip_voronoi_2d(&sq, &sites).map_err(LatticeError::Clip2)?;
    let cell = cells.into_iter().next().ok_or(LatticeError::NotInterior)?;
    if cell.boundary {
        return Err(LatticeError::NotInterior);
    }
    Ok(cell)
}

/// The height of the hexagonal-prism lattice whose cell has the smallest G (thesis Table 3.1
/// lists the prism at that height), found by golden-section search over `height` in
/// `[0.25, 4]` (spacing 1 in the plane) on the G of [`lattice_cell`], to a bracket of `tol`.
/// Returns the height and its cell.
pub fn optimal_prism(tol: f64) -> Result<(f64, Cell), LatticeError> {
    let g = |h: f64| lattice_cell(Lattice3::HexagonalPrism { height: h }).map(|c| c.g);
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (0.25f64, 4.0f64);
    let mut x1 = b - r * (b - a);
    let mut x2 = a + r * (b - a);
    let (mut f1, mut f2) = (g(x1)?, g(x2)?);
    while b - a > tol.max(1e-12) {
        if f1 <= f2 {
            b = x2;
            (x2, f2) = (x1, f1);
            x1 = b - r * (b - a);
            f1 = g(x1)?;
        } else {
            a = x1;
            (x1, f1) = (x2, f2);
            x2 = a + r * (b - a);
            f2 = g(x2)?;
        }
    }
    let h = 0.5 * (a + b);
    Ok((h, lattice_cell(Lattice3::HexagonalPrism { height: h })?))
}
