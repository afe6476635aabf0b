//! Moments of polytopes and the dimensionless second moment `G` (thesis chapter 3).
//!
//! `G` (eq. 3.4): `G(P) = (1/m) ∫_P |x - c|^2 dx / |P|^(1 + 2/m)`, `m` the dimension, `c` the
//! centroid; invariant under translation, rotation and scaling. Reference values (Table 3.1):
//! [`G2_HEXAGON`] (regular hexagon, optimal in 2D) and [`G3_TRUNCATED_OCTAHEDRON`] (the BCC
//! Voronoi cell, conjectured optimal in 3D).
//!
//! Modules:
//! - [`criteria`]: the regularity criteria of thesis 3.3 (Gmax, Gmean, Gmedian, Grmse, and the
//!   standard deviation the thesis's tables actually report), the optimal energy `E_m` of eq.
//!   3.5 and the stop rule of Algorithm 1, fixed-bin histograms (the colour map moved to
//!   `cvt_render::colormap`).
//! - [`polytopes`]: the sphere's G as a limit ([`polytopes::sphere_limit`]); the solids of
//!   Table 3.1 themselves are `geometry::polytopes`, re-exported here.
//! - [`quality`]: tetrahedron and triangle quality VQ1–VQ4, SQ1–SQ4 (thesis 5.3.4).
//! - [`surface`]: surface accuracy Dmean, Drmse, Nmean, Nrmse (thesis 5.3.3); the surfaces,
//!   closest points and evaluation points are `geometry::surface`, re-exported here.
//!
//! The moments of regions ([`Moments3`], [`Moments2`], [`mesh_moments`], ...), the compensated
//! sum, [`solid_angle`], [`bvh`] and [`rng`] moved to the `geometry` crate; they are re-exported
//! at their old paths.

pub mod criteria;
pub mod polytopes;
pub mod quality;
pub mod surface;

pub use geometry::{bvh, rng};
pub use geometry::{
    mesh_moments, outer2, outer3, polygon_moments, solid_angle, CompensatedSum, Moments2, Moments3,
};

pub use criteria::{optimal_energy, relative_error, Criteria, Dim, Histogram, StopRule};

/// G of the regular hexagon, `5 / (36 sqrt 3)` (thesis section 3.3, `G_2`).
pub const G2_HEXAGON: f64 = 0.080_187_537_387_448_03;
/// G of the truncated octahedron, `19 / (192 cbrt 2)` (thesis section 3.3, `G_3`).
pub const G3_TRUNCATED_OCTAHEDRON: f64 = 0.078_543_281_217_176_54;
/// G of the square and the cube, `1/12`.
pub const G_CUBE: f64 = 1.0 / 12.0;

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};

    fn cube() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let p = polytopes::cuboid(DVec3::ZERO, DVec3::ONE);
        (p.vertices, p.triangles)
    }

    #[test]
    fn unit_cube() {
        let (v, t) = cube();
        for o in [DVec3::ZERO, DVec3::new(0.3, -2.0, 5.0)] {
            let m = mesh_moments(&v, &t, o);
            assert!((m.volume - 1.0).abs() < 1e-14);
            assert!((m.centroid() + o - DVec3::splat(0.5)).length() < 1e-13);
            let c = m.central_second();
            assert!((c.x_axis.x - 1.0 / 12.0).abs() < 1e-13);
            assert!(c.x_axis.y.abs() < 1e-13);
            assert!((m.g() - G_CUBE).abs() < 1e-13);
        }
    }

    #[test]
    fn square_and_hexagon() {
        let sq = [
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 2.0),
            DVec2::new(0.0, 2.0),
        ];
        let m = polygon_moments(&sq, DVec2::new(5.0, 1.0));
        assert!((m.area - 4.0).abs() < 1e-14);
        assert!((m.g() - G_CUBE).abs() < 1e-14);
        let hex: Vec<DVec2> = (0..6)
            .rev()
            .map(|k| {
                let a = k as f64 * std::f64::consts::PI / 3.0;
                DVec2::new(a.cos(), a.sin()) * 3.0
            })
            .collect();
        let m = polygon_moments(&hex, DVec2::ZERO);
        assert!((m.g() - G2_HEXAGON).abs() < 1e-14, "{}", m.g());
        assert!((G2_HEXAGON - 5.0 / (36.0 * 3f64.sqrt())).abs() < 1e-17);
        assert!((G3_TRUNCATED_OCTAHEDRON - 19.0 / (192.0 * 2f64.cbrt())).abs() < 1e-17);
    }

    #[test]
    fn shift_matches_recomputation() {
        let (v, t) = cube();
        let m0 = mesh_moments(&v, &t, DVec3::ZERO);
        let d = DVec3::new(1.5, -0.25, 3.0);
        let m1 = mesh_moments(&v, &t, -d);
        let s = m0.shifted(d);
        assert!((s.first - m1.first).length() < 1e-12);
        let e = s.second - m1.second;
        assert!(e.x_axis.length() + e.y_axis.length() + e.z_axis.length() < 1e-11);
    }

    #[test]
    fn energy_about_a_site() {
        let (v, t) = cube();
        let m = mesh_moments(&v, &t, DVec3::ZERO);
        // about the centroid: 3 * 1/12; about a corner: ∫ x^2+y^2+z^2 = 1
        assert!((m.energy_about(DVec3::splat(0.5)) - 0.25).abs() < 1e-14);
        assert!((m.energy_about(DVec3::ZERO) - 1.0).abs() < 1e-14);
        let sq = [DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y];
        let m2 = polygon_moments(&sq, DVec2::ZERO);
        assert!((m2.energy_about(DVec2::splat(0.5)) - 1.0 / 6.0).abs() < 1e-15);
    }
}
