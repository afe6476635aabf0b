//! The polyhedra of thesis Table 3.1 ([`geometry::polytopes`], re-exported here) and the
//! sphere's G as the limit of inscribed geodesic spheres ([`sphere_limit`]).

pub use geometry::polytopes::*;

/// The sphere's G as the limit of inscribed geodesic spheres (Table 3.1's last row): G of
/// [`icosphere`]`(s)` for `s = 0..=levels`, then two rounds of Richardson extrapolation.
/// The error of an inscribed geodesic sphere of mesh size `h` is `a h^4 + b h^6 + ...`: the
/// `h^2` terms of the second moment and of `V^(5/3)` cancel in the ratio (measured: the error
/// falls 16-fold per subdivision, `h` halving), so the rounds eliminate `h^4` and `h^6`.
/// Returns the extrapolated value and the raw sequence.
pub fn sphere_limit(levels: u32) -> (f64, Vec<f64>) {
    assert!(levels >= 2, "two Richardson rounds need three levels");
    let g: Vec<f64> = (0..=levels).map(|s| icosphere(s, 1.0).g()).collect();
    let r1: Vec<f64> = g.windows(2).map(|w| (16.0 * w[1] - w[0]) / 15.0).collect();
    let r2: Vec<f64> = r1.windows(2).map(|w| (64.0 * w[1] - w[0]) / 63.0).collect();
    (*r2.last().expect("levels >= 2"), g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_forms() {
        // a d-simplex has ∫|x - c|^2 = V/((d+1)(d+2)) Σ|v_i - c|^2: the regular tetrahedron
        // of edge a gives G = a^2 / (40 V^(2/3)) = cbrt(72) / 40
        assert!((tetrahedron().g() - 72f64.cbrt() / 40.0).abs() < 1e-15);
        assert!((cube().g() - 1.0 / 12.0).abs() < 1e-15);
        // octahedron |x|+|y|+|z| <= 1: V = 4/3, ∫|x|^2 = 3 * 8 * (2!/5!) = 2/5
        let oct = (2.0 / 5.0) / (3.0 * (4.0f64 / 3.0).powf(5.0 / 3.0));
        assert!((octahedron().g() - oct).abs() < 1e-15);
        // the prism: ∫|x-c|^2 = 2 G_2 A^2 h + A h^3 / 12 (hexagon part + height part)
        let (s, h) = (1.3, 0.7);
        let a = 1.5 * 3f64.sqrt() * s * s;
        let i = 2.0 * crate::G2_HEXAGON * a * a * h + a * h.powi(3) / 12.0;
        let g = i / (3.0 * (a * h).powf(5.0 / 3.0));
        assert!((hexagonal_prism(s, h).g() - g).abs() < 1e-15);
    }

    #[test]
    fn sphere_limit_converges_to_the_ball() {
        // the ball: ∫|x|^2 = 4 pi / 5, V = 4 pi / 3
        let ball = (4.0 * std::f64::consts::PI / 5.0)
            / (3.0 * (4.0 * std::f64::consts::PI / 3.0f64).powf(5.0 / 3.0));
        let (g, seq) = sphere_limit(5);
        assert!(seq.windows(2).all(|w| w[1] < w[0]), "{seq:?}");
        // the raw error falls 16-fold per level (measured: 8.5e-4, 6.2e-5, 3.9e-6, 2.5e-7,
        // 1.5e-8, 9.6e-10 for levels 0..=5); level 3 alone is not 7 digits, the limit is
        assert!((seq[3] - ball).abs() > 1e-7);
        assert!((g - ball).abs() < 1e-11, "{g} vs {ball}");
    }
}
