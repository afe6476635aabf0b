//! Regularity criteria over a tessellation (thesis 3.3), the optimal CVT energy and the relative
//! error of Algorithm 1 (thesis 3.4, eq. 3.5), fixed-bin histograms of G and the fixed range of
//! G the figures colour ([`Dim::g_range`]; the colour map itself is `cvt_render::colormap`).
//!
//! # `g_rmse` and `g_std`
//!
//! The thesis defines `G_rmse = sqrt(1/n Σ (G(Ω_i) - G_m)^2)` (3.3), the root-mean-square
//! distance of the cells' G to the optimum `G_m`. That quantity can never be smaller than
//! `|Gmean - G_m|` (`g_rmse^2 = g_std^2 + (Gmean - G_m)^2`), yet every 3D `G_rmse` of Table 4.6
//! is (1.211e-3 with `Gmean - G3 = 1.707e-3`, for example): the printed tables match the standard
//! deviation of G about its mean instead. [`Criteria`] therefore reports both: [`Criteria::g_rmse`]
//! by the printed formula and [`Criteria::g_std`] about the mean.

use crate::{CompensatedSum, G2_HEXAGON, G3_TRUNCATED_OCTAHEDRON};

/// The dimension `m` of a tessellation, which fixes the optimal `G_m` (thesis 3.3).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Dim {
    /// Polygons: `G_2 = 5 / (36 sqrt 3)`, the regular hexagon.
    Two,
    /// Polyhedra: `G_3 = 19 / (192 cbrt 2)`, the truncated octahedron.
    Three,
}

impl Dim {
    /// `m` as a number.
    pub fn m(self) -> u32 {
        match self {
            Dim::Two => 2,
            Dim::Three => 3,
        }
    }

    /// The optimal `G_m` of space-filling cells (thesis 3.3).
    pub fn g_optimal(self) -> f64 {
        match self {
            Dim::Two => G2_HEXAGON,
            Dim::Three => G3_TRUNCATED_OCTAHEDRON,
        }
    }

    /// The fixed range `(lo, hi)` of G over which the workspace's figures run their colour
    /// scale (`cvt_render::colormap::ColorScale::for_dim`) and where [`Histogram::fixed`]
    /// starts: `[0.0765, 0.0885]` in 3D, `[0.0795, 0.0915]` in 2D (`G_m` lies 1.9e-3 / 0.7e-3
    /// above the lower end).
    pub fn g_range(self) -> (f64, f64) {
        match self {
            Dim::Three => (0.0765, 0.0885),
            Dim::Two => (0.0795, 0.0915),
        }
    }

    /// The dimension from `m` (2 or 3).
    pub fn from_m(m: u32) -> Option<Dim> {
        match m {
            2 => Some(Dim::Two),
            3 => Some(Dim::Three),
            _ => None,
        }
    }
}

/// The regularity criteria of thesis 3.3 over a set of cells.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Criteria {
    /// Cells with a finite G (the ones the statistics are over).
    pub cells: usize,
    /// Values that were skipped because they were not finite (empty cells have `G = NaN`).
    pub skipped: usize,
    /// `G_max = max G(Ω_i)`.
    pub g_max: f64,
    /// The smallest G (not a thesis criterion; a check that no cell beats the sphere).
    pub g_min: f64,
    /// `Gmean = 1/n Σ G(Ω_i)`.
    pub g_mean: f64,
    /// `Gmedian`: the middle value (the mean of the two middle values for an even count).
    pub g_median: f64,
    /// `G_rmse = sqrt(1/n Σ (G(Ω_i) - G_m)^2)` as printed in thesis 3.3.
    pub g_rmse: f64,
    /// `sqrt(1/n Σ (G(Ω_i) - Gmean)^2)`: what the thesis's tables report as `G_rmse` (see the
    /// module documentation).
    pub g_std: f64,
    /// The `G_m` that `g_rmse` is measured against.
    pub g_optimal: f64,
}

impl Criteria {
    /// The criteria of the finite values of `gs` (non-finite ones are counted in
    /// [`Criteria::skipped`]); `None` when no value is finite.
    pub fn of(gs: &[f64], dim: Dim) -> Option<Criteria> {
        Criteria::of_iter(gs.iter().copied(), dim)
    }

    /// The criteria over the cells with `boundary[i] == false` only (the interior cells, where
    /// Gersho's conjecture applies; thesis 3.3). `gs` and `boundary` have the same length.
    pub fn of_interior(gs: &[f64], boundary: &[bool], dim: Dim) -> Option<Criteria> {
        assert_eq!(gs.len(), boundary.len(), "one boundary flag per cell");
        Criteria::of_iter(
            gs.iter()
                .zip(boundary)
                .filter(|(_, &b)| !b)
                .map(|(&g, _)| g),
            dim,
        )
    }

    fn of_iter(gs: impl Iterator<Item = f64>, dim: Dim) -> Option<Criteria> {
        let mut skipped = 0;
        let mut v: Vec<f64> = gs
            .filter(|g| {
                let ok = g.is_finite();
                skipped += usize::from(!ok);
                ok
            })
            .collect();
        if v.is_empty() {
            return None;
        }
        v.sort_unstable_by(f64::total_cmp);
        let n = v.len();
        let mut mean = v.iter().copied().collect::<CompensatedSum>().value() / n as f64;
        if !mean.is_finite() {
            // the sum overflowed (G near f64::MAX): the mean of the values divided first
            mean = v
                .iter()
                .map(|g| g / n as f64)
                .collect::<CompensatedSum>()
                .value();
        }
        let gm = dim.g_optimal();
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        Some(Criteria {
            cells: n,
            skipped,
            g_max: v[n - 1],
            g_min: v[0],
            g_mean: mean,
            g_median: median,
            g_rmse: rms_about(&v, gm),
            g_std: rms_about(&v, mean),
            g_optimal: gm,
        })
    }
}

/// `sqrt(1/n Σ (v_i - c)^2)`; for values whose squares overflow (G near `f64::MAX` in a
/// corrupt file), the same with every difference divided by the largest first, so that a
/// finite set of values always has a finite spread.
fn rms_about(v: &[f64], c: f64) -> f64 {
    let n = v.len() as f64;
    let plain = v
        .iter()
        .map(|g| (g - c) * (g - c))
        .collect::<CompensatedSum>()
        .value();
    let r = (plain / n).sqrt();
    if r.is_finite() {
        return r;
    }
    let s = v.iter().fold(0.0f64, |a, g| a.max((g - c).abs()));
    if !(s.is_finite() && s > 0.0) {
        return r;
    }
    let scaled = v
        .iter()
        .map(|g| ((g - c) / s) * ((g - c) / s))
        .collect::<CompensatedSum>()
        .value();
    (scaled / n).sqrt() * s
}

/// The optimal CVT energy `E_m = m n (V/n)^((m+2)/m) G_m` of `n` sites in a domain of volume
/// (area) `volume`, eq. (3.5).
pub fn optimal_energy(dim: Dim, n: usize, volume: f64) -> f64 {
    let m = dim.m() as f64;
    let n = n as f64;
    m * n * (volume / n).powf((m + 2.0) / m) * dim.g_optimal()
}

/// `Error(X) = (E(X) - E_m) / E_m` (thesis 3.4).
pub fn relative_error(energy: f64, optimal: f64) -> f64 {
    (energy - optimal) / optimal
}

/// The stop rule of Algorithm 1: iterate while `Error(X) > e`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct StopRule {
    /// The target relative error `e`.
    pub rel_error: f64,
}

impl StopRule {
    /// Whether a CVT with energy `energy` may stop (`Error(X) <= e`), given `E_m`
    /// ([`optimal_energy`]).
    pub fn reached(&self, energy: f64, optimal: f64) -> bool {
        relative_error(energy, optimal) <= self.rel_error
    }
}

/// A histogram of G with fixed bins (thesis Figures 3.7, 4.6): `bins` equal bins over
/// `[lo, hi)`, plus counts below and above the range, so that histograms of different
/// tessellations can be compared bin by bin.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    /// Lower end of the first bin.
    pub lo: f64,
    /// Upper end of the last bin.
    pub hi: f64,
    /// Counts of the bins.
    pub counts: Vec<u64>,
    /// Values below `lo`.
    pub below: u64,
    /// Values at or above `hi`.
    pub above: u64,
    /// Non-finite values (not counted anywhere else).
    pub skipped: u64,
}

impl Histogram {
    /// Empty bins: `bins >= 1` equal bins over `[lo, hi)`, `lo < hi`.
    pub fn new(lo: f64, hi: f64, bins: usize) -> Histogram {
        assert!(
            lo < hi && bins >= 1,
            "histogram range [{lo}, {hi}) with {bins} bins"
        );
        Histogram {
            lo,
            hi,
            counts: vec![0; bins],
            below: 0,
            above: 0,
            skipped: 0,
        }
    }

    /// The workspace's fixed bins for G in dimension `dim`: 48 bins of width 0.0005 from
    /// 0.0765 (just below the sphere's 0.0769670, which no cell can beat) to 0.1005 in 3D;
    /// from 0.0795 (just below the disk's `1/(4 pi) = 0.0795775`) to 0.1035 in 2D. The range
    /// starts at [`Dim::g_range`]'s and is twice as wide: random sites (3D Gmean about
    /// 0.096 measured on 3000 sites in the ball) stay inside it, CVTs fill its first bins.
    pub fn fixed(dim: Dim) -> Histogram {
        let (lo, hi) = dim.g_range();
        Histogram::new(lo, lo + 2.0 * (hi - lo), 48)
    }

    /// Counts `g`.
    pub fn add(&mut self, g: f64) {
        if !g.is_finite() {
            self.skipped += 1;
        } else if g < self.lo {
            self.below += 1;
        } else if g >= self.hi {
            self.above += 1;
        } else {
            let k = ((g - self.lo) / self.bin_width()) as usize;
            let k = k.min(self.counts.len() - 1);
            self.counts[k] += 1;
        }
    }

    /// A histogram of `gs` with the bins of `self` (which is emptied first).
    pub fn filled(mut self, gs: &[f64]) -> Histogram {
        self.counts.iter_mut().for_each(|c| *c = 0);
        (self.below, self.above, self.skipped) = (0, 0, 0);
        for &g in gs {
            self.add(g);
        }
        self
    }

    /// Width of one bin.
    pub fn bin_width(&self) -> f64 {
        (self.hi - self.lo) / self.counts.len() as f64
    }

    /// `[lo, hi)` of bin `k`.
    pub fn bin(&self, k: usize) -> (f64, f64) {
        let w = self.bin_width();
        (self.lo + k as f64 * w, self.lo + (k + 1) as f64 * w)
    }

    /// All finite values counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum::<u64>() + self.below + self.above
    }

    /// The histogram as text, one line per bin (`[lo, hi) count ####`), bars scaled to at most
    /// `width` characters; the out-of-range counts on lines of their own when non-zero
    /// (`< lo` first, `>= hi` last), with their share of the values, so that none is dropped
    /// silently.
    pub fn to_text(&self, width: usize) -> String {
        use std::fmt::Write as _;
        let top = self
            .counts
            .iter()
            .chain([&self.below, &self.above])
            .copied()
            .max()
            .unwrap_or(0)
            .max(1);
        let bar = |c: u64| "#".repeat(((c as f64 / top as f64) * width as f64).round() as usize);
        let share = |c: u64| {
            format!(
                "  ({:.1} % of the cells, outside the fixed bins)",
                100.0 * c as f64 / self.total().max(1) as f64
            )
        };
        let mut s = String::new();
        if self.below > 0 {
            let _ = writeln!(
                s,
                "        < {:.5} {:>8} {}{}",
                self.lo,
                self.below,
                bar(self.below),
                share(self.below)
            );
        }
        for (k, &c) in self.counts.iter().enumerate() {
            let (a, b) = self.bin(k);
            let _ = writeln!(s, "[{a:.5}, {b:.5}) {c:>8} {}", bar(c));
        }
        if self.above > 0 {
            let _ = writeln!(
                s,
                "       >= {:.5} {:>8} {}{}",
                self.hi,
                self.above,
                bar(self.above),
                share(self.above)
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn criteria_by_hand() {
        let g3 = G3_TRUNCATED_OCTAHEDRON;
        let gs = [0.080, 0.079, f64::NAN, 0.082, 0.081];
        let c = Criteria::of(&gs, Dim::Three).unwrap();
        assert_eq!((c.cells, c.skipped), (4, 1));
        assert_eq!(c.g_max, 0.082);
        assert_eq!(c.g_min, 0.079);
        assert!((c.g_mean - 0.0805).abs() < 1e-16);
        assert!((c.g_median - 0.0805).abs() < 1e-16);
        let rmse = ((gs[0] - g3).powi(2)
            + (gs[1] - g3).powi(2)
            + (gs[3] - g3).powi(2)
            + (gs[4] - g3).powi(2))
            / 4.0;
        assert!((c.g_rmse - rmse.sqrt()).abs() < 1e-16);
        // std of {-1.5, -0.5, 0.5, 1.5} e-3 = sqrt(5/4) e-3
        assert!((c.g_std - 1.25f64.sqrt() * 1e-3).abs() < 1e-16);
        // rmse^2 = std^2 + (mean - G3)^2: rmse can never be below |mean - G3|
        assert!((c.g_rmse.powi(2) - c.g_std.powi(2) - (c.g_mean - g3).powi(2)).abs() < 1e-18);
        let odd = Criteria::of(&[0.3, 0.1, 0.2], Dim::Two).unwrap();
        assert_eq!(odd.g_median, 0.2);
        assert_eq!(odd.g_optimal, G2_HEXAGON);
        assert!(Criteria::of(&[f64::NAN], Dim::Two).is_none());
        let int = Criteria::of_interior(&[0.1, 0.2, 0.3], &[true, false, false], Dim::Two).unwrap();
        assert_eq!(int.cells, 2);
        assert!((int.g_mean - 0.25).abs() < 1e-16);
    }

    #[test]
    fn huge_finite_values_give_finite_criteria() {
        let c = Criteria::of(&[1e308, 0.08, 1.7e308], Dim::Three).unwrap();
        for x in [c.g_max, c.g_mean, c.g_median, c.g_rmse, c.g_std] {
            assert!(x.is_finite(), "{c:?}");
        }
        let mean = 1e308 / 3.0 + 1.7e308 / 3.0 + 0.08 / 3.0;
        assert!((c.g_mean - mean).abs() < 1e-12 * mean, "{c:?}");
        assert!(c.g_rmse > 1e308 && c.g_std > 1e307, "{c:?}");
    }

    #[test]
    fn optimal_energy_of_a_lattice() {
        // n unit cubes: E = Σ ∫ |x - x_i|^2 = n * 3 * (1/12) = n/4; a cube lattice has
        // E / E_3 = G_cube / G_3
        let n = 1000;
        let e3 = optimal_energy(Dim::Three, n, n as f64);
        assert!((e3 - 3.0 * n as f64 * G3_TRUNCATED_OCTAHEDRON).abs() < 1e-12);
        let err = relative_error(n as f64 / 4.0, e3);
        assert!((err - (1.0 / 12.0 / G3_TRUNCATED_OCTAHEDRON - 1.0)).abs() < 1e-14);
        assert!(StopRule { rel_error: 0.07 }.reached(n as f64 / 4.0, e3));
        assert!(!StopRule { rel_error: 0.05 }.reached(n as f64 / 4.0, e3));
        // 2D: squares of side 2 (area 4): E = n * 2 * 4^2 / 12
        let e2 = optimal_energy(Dim::Two, 10, 40.0);
        assert!((e2 - 2.0 * 10.0 * 16.0 * G2_HEXAGON).abs() < 1e-12);
    }

    #[test]
    fn histogram_bins() {
        let mut h = Histogram::new(0.0, 1.0, 4);
        for g in [-0.1, 0.0, 0.24, 0.25, 0.5, 0.99, 1.0, f64::NAN] {
            h.add(g);
        }
        assert_eq!(h.counts, vec![2, 1, 1, 1]);
        assert_eq!((h.below, h.above, h.skipped, h.total()), (1, 1, 1, 7));
        let text = h.to_text(10);
        assert_eq!(text.lines().count(), 6, "{text}");
        assert!(
            text.lines().last().unwrap().contains(">= 1.00000        1")
                && text.contains("(14.3 % of the cells, outside the fixed bins)"),
            "{text}"
        );
        let f = Histogram::fixed(Dim::Three).filled(&[G3_TRUNCATED_OCTAHEDRON, 1.0 / 12.0]);
        assert_eq!(f.total(), 2);
        let k = ((G3_TRUNCATED_OCTAHEDRON - f.lo) / f.bin_width()) as usize;
        assert_eq!(f.counts[k], 1);
    }
}
