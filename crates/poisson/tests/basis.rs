//! Identities of the B-spline basis, property-tested.

use poisson::bspline::{eval, refine, Tables};
use proptest::prelude::*;

proptest! {
    /// The folded degree-2 B-splines of a depth sum to one on all of [0, 1] (the Neumann
    /// reflection keeps the partition of unity up to the faces), their derivatives to zero.
    #[test]
    fn functions_of_a_depth_sum_to_one(d in 0u32..11, x in 0.0f64..=1.0) {
        let (v, n) = eval(d, x);
        let s: f64 = v[..n].iter().map(|e| e.1).sum();
        let g: f64 = v[..n].iter().map(|e| e.2).sum();
        prop_assert!((s - 1.0).abs() < 1e-12, "sum {}", s);
        prop_assert!(g.abs() < 1e-9 * (1u64 << d) as f64, "derivative sum {}", g);
        prop_assert!(v[..n].iter().all(|e| e.1 >= -1e-15));
    }

    /// A coarse function equals its refinement on the next depth.
    #[test]
    fn two_scale_relation(d in 1u32..9, i_frac in 0.0f64..1.0, x in 0.0f64..1.0) {
        let i = ((i_frac * (1u64 << (d - 1)) as f64) as u32).min((1u32 << (d - 1)) - 1);
        let at = |dd: u32, j: u32| { let (v, n) = eval(dd, x); v[..n].iter().find(|e| e.0 == j).map_or(0.0, |e| e.1) };
        let (c, m) = refine(i, d);
        let fine: f64 = c[..m].iter().map(|&(j, w)| w * at(d, j)).sum();
        prop_assert!((fine - at(d - 1, i)).abs() < 1e-12);
    }
}

/// Row sums of the stiffness matrix vanish (constants are in the space and have no gradient),
/// and the mass matrix sums to one (the integral of the partition of unity).
#[test]
fn stiffness_annihilates_constants_and_mass_sums_to_one() {
    let t = Tables::new(6);
    for d in 0..=6u32 {
        let res = 1u32 << d;
        let mut total = 0.0;
        for i in 0..res {
            let (mut dd, mut vv) = (0.0, 0.0);
            for j in i.saturating_sub(2)..(i + 3).min(res) {
                dd += t.same(d, i, j).dd;
                vv += t.same(d, i, j).vv;
            }
            assert!(dd.abs() < 1e-9, "depth {d} row {i}: {dd}");
            total += vv;
        }
        assert!((total - 1.0).abs() < 1e-12, "depth {d}: {total}");
    }
}
