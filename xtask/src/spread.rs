//! Which spread of G a thesis table prints in its "Grmse" column (issue 21, item 2).
//!
//! Thesis 3.3 defines `Grmse = sqrt(1/n Σ (G_i - G_m)^2)` about the optimum `G_m` of the
//! dimension; that can never be below `|Gmean - G_m|` (`Grmse^2 = Gstd^2 + (Gmean - G_m)^2`,
//! `Gstd` the standard deviation about the mean). Every 3D "Grmse" of Table 4.6 is below it, so
//! those tables print `Gstd` (decision 0005); in 2D the printed formula is possible and the
//! digits have to decide. [`decide`] does it per table, from evidence, in this order:
//!
//! 1. **Impossibility.** A row whose printed "Grmse" is smaller than `|Gmean - G_m|` (both
//!    widened by half a unit of their last printed digit) cannot be the printed formula: the
//!    table prints `Gstd`.
//! 2. **Deterministic rows** (a lattice, or the hierarchy started from one: no seed), when the
//!    table has any: the candidate whose values are nearer the thesis's (mean `|ln(thesis /
//!    ours)|`).
//! 3. Otherwise **all rows** the same way. Random rows compare one of our seeds with one of the
//!    thesis's, and our runs converge further (to `||g||/||X|| < 1e-10`), so they are weaker
//!    evidence: both scores are printed, and a disagreement between the deterministic and the
//!    random rows is said.
//!
//! The verdicts of `reproduce` that use a spread of G take the candidate decided here for their
//! table.

use std::fmt;

/// One of the two spreads of G the thesis's "Grmse" column can be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spread {
    /// The printed formula: the root-mean-square distance of the `G_i` to the optimum `G_m`.
    Rmse,
    /// The standard deviation of the `G_i` about their mean.
    Std,
}

impl Spread {
    /// This spread out of a row's two values.
    pub fn pick(self, rmse: f64, std: f64) -> f64 {
        match self {
            Spread::Rmse => rmse,
            Spread::Std => std,
        }
    }
}

impl fmt::Display for Spread {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Spread::Rmse => "Grmse (printed formula)",
            Spread::Std => "Gstd",
        })
    }
}

/// One row of a thesis table beside ours.
#[derive(Clone, Debug)]
pub struct Fit {
    /// The row's label, e.g. "(f)" or "level 3".
    pub label: String,
    /// The thesis's Gmean.
    pub thesis_mean: f64,
    /// The thesis's "Grmse".
    pub thesis_spread: f64,
    /// Our printed-formula Grmse.
    pub rmse: f64,
    /// Our Gstd.
    pub std: f64,
    /// The row has no seed (a lattice, or a hierarchy started from one).
    pub deterministic: bool,
}

impl Fit {
    /// The row `label` from a thesis row `[Gmax, Gmean, Gmedian, "Grmse", ...]` (Gmean printed
    /// ×1e-2, "Grmse" ×`spread_scale`) and our `rmse` / `std`; `None` when the row has no "Grmse".
    pub fn of_row(
        label: String,
        thesis: &[f64],
        spread_scale: f64,
        (rmse, std): (f64, f64),
        deterministic: bool,
    ) -> Option<Fit> {
        let (&mean, &spread) = (thesis.get(1)?, thesis.get(3)?);
        Some(Fit {
            label,
            thesis_mean: mean * 1e-2,
            thesis_spread: spread * spread_scale,
            rmse,
            std,
            deterministic,
        })
    }
}

/// The decision for one table, with its evidence.
#[derive(Clone, Debug)]
pub struct Decision {
    /// The spread the table's verdicts use.
    pub spread: Spread,
    /// One sentence of evidence, for the results page.
    pub why: String,
}

/// Mean `|ln(thesis / ours)|` of `rows` for `s`, or `None` without a finite term.
fn misfit(rows: &[&Fit], s: Spread) -> Option<f64> {
    let terms: Vec<f64> = rows
        .iter()
        .map(|r| (r.thesis_spread / s.pick(r.rmse, r.std)).ln().abs())
        .filter(|v| v.is_finite())
        .collect();
    (!terms.is_empty()).then(|| terms.iter().sum::<f64>() / terms.len() as f64)
}

/// The candidate nearer the thesis over `rows` and both scores, `None` without evidence.
fn nearer(rows: &[&Fit]) -> Option<(Spread, f64, f64)> {
    let (r, s) = (misfit(rows, Spread::Rmse)?, misfit(rows, Spread::Std)?);
    Some((if r < s { Spread::Rmse } else { Spread::Std }, r, s))
}

fn labels(rows: &[&Fit]) -> String {
    rows.iter()
        .map(|r| r.label.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Which spread the thesis printed for a table (the module's rules). `g_opt` is the optimum
/// `G_m` of the dimension; `mean_unit` and `spread_unit` the last printed digit of the
/// thesis's Gmean and "Grmse" (e.g. `1e-5` for `8.066 ×1e-2`, `1e-6` for `1.090 ×1e-3`).
pub fn decide(rows: &[Fit], g_opt: f64, mean_unit: f64, spread_unit: f64) -> Decision {
    let slack = 0.5 * (mean_unit + spread_unit);
    if let Some(r) = rows
        .iter()
        .find(|r| r.thesis_spread + slack < (r.thesis_mean - g_opt).abs())
    {
        return Decision {
            spread: Spread::Std,
            why: format!(
                "the printed formula is impossible: in row {} the thesis's \"Grmse\" {:.4e} is below |Gmean - G_m| = {:.4e}",
                r.label,
                r.thesis_spread,
                (r.thesis_mean - g_opt).abs()
            ),
        };
    }
    let det: Vec<&Fit> = rows.iter().filter(|r| r.deterministic).collect();
    let all: Vec<&Fit> = rows.iter().collect();
    let score = |(s, r, d): (Spread, f64, f64), which: &str| {
        format!("{which}: mean |ln(thesis / ours)| {r:.3} for Grmse (printed formula), {d:.3} for Gstd, so {s}")
    };
    match (nearer(&det), nearer(&all)) {
        (Some(d), a) => {
            let mut why = score(d, &format!("the deterministic rows ({})", labels(&det)));
            if let Some(a) = a {
                why.push_str(&format!("; {}", score(a, "all rows")));
                if a.0 != d.0 {
                    why.push_str(" (the rows disagree; the deterministic ones decide)");
                }
            }
            Decision { spread: d.0, why }
        }
        (None, Some(a)) => Decision {
            spread: a.0,
            why: score(
                a,
                &format!("no deterministic row; all rows ({})", labels(&all)),
            ),
        },
        (None, None) => Decision {
            spread: Spread::Std,
            why: "no row to compare: Gstd, as in 3D (decision 0005)".into(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G2: f64 = 0.080_187_537;

    fn fit(label: &str, mean: f64, th: f64, rmse: f64, std: f64, det: bool) -> Fit {
        Fit {
            label: label.into(),
            thesis_mean: mean,
            thesis_spread: th,
            rmse,
            std,
            deterministic: det,
        }
    }

    #[test]
    fn a_spread_below_the_mean_offset_rules_out_the_printed_formula() {
        // Table 4.6 (a): "Grmse" 1.211e-3 while |Gmean - G3| = 1.707e-3
        let g3 = 0.078_543_3;
        let rows = [fit("(a)", 0.08025, 1.211e-3, 2.0e-3, 1.2e-3, false)];
        let d = decide(&rows, g3, 1e-5, 1e-6);
        assert_eq!(d.spread, Spread::Std);
        assert!(
            d.why.contains("impossible") && d.why.contains("(a)"),
            "{}",
            d.why
        );
    }

    #[test]
    fn the_rounding_slack_keeps_a_borderline_row_possible() {
        // |Gmean - G_m| exceeds the spread by less than half a unit of each printed digit
        let rows = [fit("(x)", G2 + 1.0004e-3, 1.0e-3, 1.0e-3, 0.5e-3, false)];
        assert_eq!(decide(&rows, G2, 1e-5, 1e-6).spread, Spread::Rmse);
    }

    #[test]
    fn deterministic_rows_decide_over_random_ones() {
        let rows = [
            // random rows nearer the printed formula
            fit("(a)", 0.08101, 1.160e-3, 1.212e-3, 0.930e-3, false),
            fit("(c)", 0.08075, 1.100e-3, 0.908e-3, 0.788e-3, false),
            // the lattice nearer Gstd
            fit("(f)", 0.08066, 1.090e-3, 1.169e-3, 1.070e-3, true),
        ];
        let d = decide(&rows, G2, 1e-5, 1e-6);
        assert_eq!(d.spread, Spread::Std);
        assert!(
            d.why.contains("disagree") && d.why.contains("(f)"),
            "{}",
            d.why
        );
    }

    #[test]
    fn without_deterministic_rows_all_rows_decide() {
        let rows = [
            fit("level 0", 0.08458, 5.234e-3, 5.341e-3, 2.562e-3, false),
            fit("level 4", 0.08066, 0.883e-3, 0.965e-3, 0.771e-3, false),
        ];
        let d = decide(&rows, G2, 1e-5, 1e-6);
        assert_eq!(d.spread, Spread::Rmse);
        assert!(d.why.starts_with("no deterministic row"), "{}", d.why);
    }

    #[test]
    fn no_comparable_row_falls_back_to_the_3d_choice() {
        let rows = [fit("(a)", 0.081, 1e-3, f64::NAN, f64::NAN, false)];
        assert_eq!(decide(&rows, G2, 1e-5, 1e-6).spread, Spread::Std);
        assert_eq!(decide(&[], G2, 1e-5, 1e-6).spread, Spread::Std);
        assert_eq!(Spread::Rmse.pick(1.0, 2.0), 1.0);
        assert_eq!(Spread::Std.pick(1.0, 2.0), 2.0);
    }
}
