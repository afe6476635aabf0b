//! Numbers that check what a simulation did (issue 19's "checked by numbers, not only
//! pictures"): how closely held cells follow their acquired poses, whether a cell went through
//! the ground, the order in which an effect released its cells, where the rupture struck.

use super::body::CellBody;
use super::run::{Recording, Scene};
use glam::DVec3;
use tessellation::Adjacency;

/// The mean cell size `h = (V / N)^(1/3)` of bodies of density `density`.
pub fn mean_size(bodies: &[CellBody], density: f64) -> f64 {
    let v: f64 = bodies.iter().map(|b| b.mass / density).sum();
    (v / bodies.len().max(1) as f64).cbrt()
}

/// Per recorded frame `k` (time `k / fps`): the mean distance, over cells held at that time,
/// between each cell's simulated centroid and its acquired one (`NaN` where none is held).
pub fn follow_deviation(rec: &Recording, scene: &Scene<'_>) -> Vec<f64> {
    let t0 = scene.acquired.start();
    rec.poses
        .iter()
        .enumerate()
        .map(|(k, poses)| {
            let t = k as f64 / rec.fps;
            let (mut sum, mut n) = (0.0, 0usize);
            for (i, (b, &p)) in scene.bodies.iter().zip(&scene.patch).enumerate() {
                if rec.released_at[i].is_some_and(|r| r <= t) {
                    continue;
                }
                let want = scene.acquired.target(p, b.centroid, t0 + t).position;
                sum += poses[i].apply(b.centroid).distance(want);
                n += 1;
            }
            if n == 0 {
                f64::NAN
            } else {
                sum / n as f64
            }
        })
        .collect()
}

/// Below the ground: over every recorded frame, the deepest hull vertex under the plane at
/// `ground` along `up` (0 if none), and how many cells had their centroid under it at some
/// frame (a cell that tunnelled).
pub fn below_ground(rec: &Recording, bodies: &[CellBody], ground: f64, up: DVec3) -> (f64, usize) {
    let mut deepest: f64 = 0.0;
    let mut through = vec![false; bodies.len()];
    for poses in &rec.poses {
        for (i, b) in bodies.iter().enumerate() {
            let pose = poses[i];
            for v in &b.hull {
                deepest = deepest.max(ground - pose.apply(*v).dot(up));
            }
            through[i] |= pose.apply(b.centroid).dot(up) < ground;
        }
    }
    (deepest, through.iter().filter(|&&x| x).count())
}

/// Spearman's rank correlation of `a` and `b` (equal lengths; ties get their mean rank); `NaN`
/// for fewer than two values or a constant sequence.
pub fn rank_correlation(a: &[f64], b: &[f64]) -> f64 {
    let (ra, rb) = (ranks(a), ranks(b));
    let n = ra.len() as f64;
    if ra.len() < 2 || ra.len() != rb.len() {
        return f64::NAN;
    }
    let mean = (n + 1.0) / 2.0;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        sab += (x - mean) * (y - mean);
        saa += (x - mean) * (x - mean);
        sbb += (y - mean) * (y - mean);
    }
    sab / (saa * sbb).sqrt()
}

/// 1-based ranks of `v`, ties sharing their mean rank.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&i, &j| v[i].total_cmp(&v[j]));
    let mut r = vec![0.0; v.len()];
    let mut k = 0;
    while k < order.len() {
        let mut end = k + 1;
        while end < order.len() && v[order[end]] == v[order[k]] {
            end += 1;
        }
        let shared = (k + end + 1) as f64 / 2.0;
        for &i in &order[k..end] {
            r[i] = shared;
        }
        k = end;
    }
    r
}

/// The graph distance (edges of `adjacency`) of every cell from the nearest cell of
/// `sources`; `None` for cells in components without a source.
pub fn graph_distance(adjacency: &Adjacency, sources: &[usize]) -> Vec<Option<usize>> {
    let n = adjacency.offsets.len().saturating_sub(1);
    let mut d = vec![None; n];
    let mut queue = std::collections::VecDeque::new();
    for &s in sources.iter().filter(|&&s| s < n) {
        d[s] = Some(0);
        queue.push_back(s);
    }
    while let Some(c) = queue.pop_front() {
        let next = d[c].map_or(0, |x| x + 1);
        for &m in adjacency.of(c as u32) {
            let m = m as usize;
            if d[m].is_none() {
                d[m] = Some(next);
                queue.push_back(m);
            }
        }
    }
    d
}

/// Ordered by `key`, how often the next cell's `when` is earlier (0: `when` never decreases as
/// `key` grows; equal keys in any order).
pub fn order_violations(key: &[f64], when: &[f64]) -> usize {
    let mut order: Vec<usize> = (0..key.len().min(when.len())).collect();
    order.sort_by(|&a, &b| key[a].total_cmp(&key[b]).then(when[a].total_cmp(&when[b])));
    order
        .windows(2)
        .filter(|w| key[w[1]] > key[w[0]] && when[w[1]] < when[w[0]])
        .count()
}

/// Grouped by equal `when` (in increasing order), the mean of `key` of each group.
pub fn group_means(when: &[f64], key: &[f64]) -> Vec<(f64, f64)> {
    let mut order: Vec<usize> = (0..when.len().min(key.len())).collect();
    order.sort_by(|&a, &b| when[a].total_cmp(&when[b]));
    let mut out: Vec<(f64, f64, usize)> = Vec::new();
    for i in order {
        match out.last_mut() {
            Some((w, sum, n)) if *w == when[i] => {
                *sum += key[i];
                *n += 1;
            }
            _ => out.push((when[i], key[i], 1)),
        }
    }
    out.into_iter().map(|(w, s, n)| (w, s / n as f64)).collect()
}

/// Of the released cells: each one's release time, paired with `key` of it (cells never
/// released left out).
pub fn release_order(rec: &Recording, key: &[f64]) -> (Vec<f64>, Vec<f64>) {
    rec.released_at
        .iter()
        .zip(key)
        .filter_map(|(r, &k)| r.map(|r| (r, k)))
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_and_their_correlation() {
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
        assert!((rank_correlation(&[1.0, 2.0, 3.0], &[10.0, 20.0, 90.0]) - 1.0).abs() < 1e-12);
        assert!((rank_correlation(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
        assert!(rank_correlation(&[1.0], &[1.0]).is_nan());
    }

    #[test]
    fn orders_and_groups() {
        // keys 1 < 2 < 3 released at 0, 0, 1: in order; then 3 released before 2: one violation
        assert_eq!(order_violations(&[1.0, 2.0, 3.0], &[0.0, 0.0, 1.0]), 0);
        assert_eq!(order_violations(&[1.0, 2.0, 3.0], &[0.0, 1.0, 0.5]), 1);
        let g = group_means(&[1.0, 0.0, 1.0], &[4.0, 1.0, 2.0]);
        assert_eq!(g, vec![(0.0, 1.0), (1.0, 3.0)]);
    }

    #[test]
    fn graph_distance_stops_at_the_component() {
        // a path 0 - 1 - 2 and a separate pair 3 - 4
        let a = Adjacency::from_lists(vec![vec![1], vec![0, 2], vec![1], vec![4], vec![3]]);
        let d = graph_distance(&a, &[0]);
        assert_eq!(d, vec![Some(0), Some(1), Some(2), None, None]);
    }
}
