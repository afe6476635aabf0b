//! Lattice bases (thesis 3.3): where the initialisations place lattice sites, and whose cells
//! `voronoi_clip::lattice` computes.

use glam::{DVec2, DVec3};

/// A 3D lattice with nearest-neighbour distance 1 (the prism's layers 1 apart in the plane).
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Lattice3 {
    /// `Z^3`: cells are unit cubes.
    Cubic,
    /// Body-centred cubic: cells are truncated octahedra (the optimal lattice, `G_3`).
    Bcc,
    /// Face-centred cubic: cells are rhombic dodecahedra.
    Fcc,
    /// Layers of the hexagonal (triangular) planar lattice stacked `height` apart: cells are
    /// hexagonal prisms of side `1/sqrt 3` and the given height.
    HexagonalPrism {
        /// Distance between the layers (positive, finite).
        height: f64,
    },
}

impl Lattice3 {
    /// The basis vectors.
    pub fn basis(&self) -> [DVec3; 3] {
        match *self {
            Lattice3::Cubic => [DVec3::X, DVec3::Y, DVec3::Z],
            // nearest neighbours at (±1, ±1, ±1) / sqrt 3 * ... scaled to distance 1
            Lattice3::Bcc => {
                let s = 1.0 / 3f64.sqrt();
                [
                    DVec3::new(1.0, 1.0, -1.0) * s,
                    DVec3::new(1.0, -1.0, 1.0) * s,
                    DVec3::new(-1.0, 1.0, 1.0) * s,
                ]
            }
            Lattice3::Fcc => {
                let s = 1.0 / 2f64.sqrt();
                [
                    DVec3::new(1.0, 1.0, 0.0) * s,
                    DVec3::new(1.0, 0.0, 1.0) * s,
                    DVec3::new(0.0, 1.0, 1.0) * s,
                ]
            }
            Lattice3::HexagonalPrism { height } => [
                DVec3::X,
                DVec3::new(0.5, 0.75f64.sqrt(), 0.0),
                DVec3::new(0.0, 0.0, height),
            ],
        }
    }
}

/// A 2D lattice with nearest-neighbour distance 1.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Lattice2 {
    /// `Z^2`: cells are unit squares.
    Square,
    /// The hexagonal (triangular) lattice: cells are regular hexagons (optimal, `G_2`).
    Hexagonal,
}

impl Lattice2 {
    /// The basis vectors.
    pub fn basis(&self) -> [DVec2; 2] {
        match self {
            Lattice2::Square => [DVec2::X, DVec2::Y],
            Lattice2::Hexagonal => [DVec2::X, DVec2::new(0.5, 0.75f64.sqrt())],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_neighbours_at_distance_one() {
        for l in [
            Lattice3::Cubic,
            Lattice3::Bcc,
            Lattice3::Fcc,
            Lattice3::HexagonalPrism { height: 1.0 },
        ] {
            for b in l.basis() {
                assert!((b.length() - 1.0).abs() < 1e-15, "{l:?}");
            }
        }
        for l in [Lattice2::Square, Lattice2::Hexagonal] {
            for b in l.basis() {
                assert!((b.length() - 1.0).abs() < 1e-15, "{l:?}");
            }
        }
    }
}
