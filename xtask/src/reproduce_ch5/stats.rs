//! Statistics over the data sets: ranks, the sign test, quantiles.

use super::rows::Row;

pub(super) fn ranks(values: &[f64]) -> Vec<f64> {
    let key = |v: f64| if v.is_finite() { v } else { f64::INFINITY };
    values
        .iter()
        .map(|&v| {
            let less = values.iter().filter(|&&w| key(w) < key(v)).count();
            let equal = values.iter().filter(|&&w| key(w) == key(v)).count();
            less as f64 + (equal as f64 + 1.0) / 2.0
        })
        .collect()
}

/// Two-sided sign test: the probability of a split at least as uneven as `wins : losses` when
/// both are equally likely.
pub(super) fn sign_test(wins: usize, losses: usize) -> f64 {
    let n = wins + losses;
    if n == 0 {
        return 1.0;
    }
    let k = wins.min(losses);
    // sum_{i <= k} C(n, i) / 2^n, doubled
    let mut c = 1.0f64;
    let mut s = 0.0;
    for i in 0..=k {
        if i > 0 {
            c *= (n - i + 1) as f64 / i as f64;
        }
        s += c;
    }
    (2.0 * s / 2f64.powi(n as i32)).min(1.0)
}

pub(super) fn accuracy_values(r: &Row) -> [f64; 4] {
    r.acc
        .map_or([f64::NAN; 4], |a| [a.d_mean, a.d_rmse, a.n_mean, a.n_rmse])
}

pub(super) fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * q).round() as usize]
}
