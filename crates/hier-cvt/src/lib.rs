//! Hierarchical centroidal Voronoi tessellation (thesis chapter 4, Wang et al. 2016).
//!
//! From a target number `n` of sites and a number `s` of subdivisions:
//! 1. the schedule (4.1.2): `s` is capped at `floor(log_a n)` (`a = 4` in 2D, 8 in 3D: a site of
//!    a hexagonal / BCC lattice has 6 / 14 Delaunay edges, each shared by two sites), `b_s = n`,
//!    `b_i = floor(b_{i+1} / a)`, `k_0 = floor(b_1 / a)` ([`schedule`]);
//! 2. an initial CVT of `k_0` sites (4.1.4): random sites or a hexagonal / BCC lattice, then
//!    L-BFGS;
//! 3. `s` times: subdivide by adding the midpoint of every Delaunay edge ([`delaunay_edges`]),
//!    top up to `b_i` with random sites in distinct boundary cells ([`TopUp`]: by default the
//!    `b_i - k_i` largest ones), update with L-BFGS.
//!
//! Midpoints outside the shape are not added: their cells would be empty or mostly outside,
//! and the top-up in boundary cells restores the count. When a subdivision gives more than
//! `b_i` sites (a Delaunay graph with more than 6 / 14 edges a site, e.g. after a poor coarse
//! CVT), the midpoints of the longest edges are dropped, deterministically; [`Level::dropped`]
//! says how many.

use cvt_opt::{initial_sites, lbfgs, CvtError, Domain, Init, Outcome, Progress, Stop};
use delaunay3::{BuildOptions, Triangulation};
use glam::DVec3;
use regularity::{Criteria, Dim};
use std::time::Instant;

/// How the coarse CVT of `k_0` sites starts (thesis 4.1.4).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Start {
    /// Uniform random sites (the seed), then L-BFGS.
    Random,
    /// A hexagonal (2D) or BCC (3D) lattice with about `k_0` sites inside, then L-BFGS.
    Lattice,
}

/// Which boundary cells get the `b_i - k_i` top-up sites (thesis 4.1.2: "we randomly sample
/// `b_i - k_i` new sites inside the boundary Voronoi cells. When a new site is inserted into a
/// boundary cell, this cell is then removed from the list of candidate boundary cells"; which
/// cells is not said). Either way each chosen cell gets one uniform random point of itself.
///
/// Measured (issue 21, item 5; `cvt-integration`'s example `hier_lattice_rows`, lattice start,
/// one subdivision, to `||g||/||X|| < 1e-10`): square, 1033 sites, 29 top-up sites, Gmean over 8
/// to 12 seeds: [`TopUp::Random`] median 8.0825e-2 (8.0800-8.0891), [`TopUp::Largest`] median
/// 8.0767e-2 (8.0737-8.0780), the thesis's Table 4.4 (e) 8.077e-2; five-branch star, 10025 sites,
/// ~225 top-up sites: 8.0553e-2 (8.0548-8.0566) against 8.0519e-2 (8.0506-8.0538), the thesis's
/// Table 4.5 (g) 8.054e-2. A random cell is, like a random point, more often a large one, but
/// small cells still get sites that a large neighbour then lacks.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum TopUp {
    /// The `b_i - k_i` boundary cells of largest volume (area), one site each (the default).
    Largest,
    /// Distinct boundary cells in the order random points of the shape fall into them (cells
    /// chosen with probability growing with their volume).
    Random,
}

/// Options of [`hierarchical`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct HierOptions {
    /// Subdivisions `s` asked for (capped at `floor(log_a n)`).
    pub subdivisions: u32,
    /// The coarse CVT's start.
    pub start: Start,
    /// Seed of the random choices (initial sites, top-up sites).
    pub seed: u64,
    /// Stop rule of the coarse levels (the thesis: `||g|| / ||X|| < 1e-10`).
    pub coarse: Stop,
    /// Stop rule of the last level.
    pub last: Stop,
    /// Which boundary cells get the top-up sites.
    pub top_up: TopUp,
}

impl Default for HierOptions {
    fn default() -> Self {
        HierOptions {
            subdivisions: u32::MAX,
            start: Start::Random,
            seed: 0,
            coarse: Stop::default(),
            last: Stop::default(),
            top_up: TopUp::Largest,
        }
    }
}

/// The schedule of thesis 4.1.2 for `n` sites and `s` subdivisions in dimension `dim`: the
/// subdivisions used (`min(s, floor(log_a n))`), `k_0`, and the targets `b_1, ..., b_s`
/// (`b_s = n`).
pub fn schedule(n: usize, s: u32, dim: Dim) -> (u32, usize, Vec<usize>) {
    let a = if dim == Dim::Two { 4usize } else { 8 };
    // floor(log_a n) in integers
    let mut cap = 0u32;
    let mut p = a;
    while p <= n {
        cap += 1;
        p = p.saturating_mul(a);
    }
    let s = s.min(cap);
    let mut b = vec![0usize; s as usize];
    if s > 0 {
        b[s as usize - 1] = n;
        for i in (0..s as usize - 1).rev() {
            b[i] = b[i + 1] / a;
        }
    }
    let k0 = if s > 0 { b[0] / a } else { n };
    (s, k0, b)
}

/// One level of the hierarchy (thesis Table 4.1, plus the update's cost and result).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Level {
    /// 0 for the coarse CVT, `i` after the `i`-th subdivision.
    pub level: usize,
    /// The target `b_i` (`k_0` at level 0).
    pub target: usize,
    /// `k_i`: sites after the subdivision (the initial sites at level 0).
    pub subdivided: usize,
    /// `b_i - k_i`: sites added at random in distinct boundary cells.
    pub added: usize,
    /// Midpoints dropped because the subdivision exceeded `b_i`.
    pub dropped: usize,
    /// Midpoints not added because they fell outside the shape.
    pub outside: usize,
    /// L-BFGS iterations of the update.
    pub iterations: usize,
    /// Energy evaluations (clips) of the level, subdivision included.
    pub clips: usize,
    /// `E(X)` after the update.
    pub energy: f64,
    /// `(E - E_m) / E_m` after the update.
    pub rel_error: f64,
    /// Criteria of the updated CVT.
    pub criteria: Option<Criteria>,
    /// Seconds of the level.
    pub seconds: f64,
    /// The level's optimised sites (flat, `m` coordinates a site): pictures of the levels
    /// (thesis Figures 4.4 and 4.8).
    pub sites: Vec<f64>,
}

/// The result of [`hierarchical`].
#[derive(Clone, Debug)]
pub struct HierOutcome {
    /// The final CVT (the last level's L-BFGS outcome).
    pub outcome: Outcome,
    /// Every level, coarse first.
    pub levels: Vec<Level>,
    /// Subdivisions used.
    pub subdivisions: u32,
    /// Total energy evaluations.
    pub clips: usize,
}

/// The undirected Delaunay edges of `sites` (flat, `m` = 2 or 3 coordinates each), each once
/// with its smaller index first: spade's triangulation in 2D, `delaunay3` in 3D. Fewer than
/// `m + 1` sites, or all on a line (plane), give the edges of whatever the triangulation has.
pub fn delaunay_edges(sites: &[f64], m: usize) -> Result<Vec<[u32; 2]>, CvtError> {
    if m == 3 {
        let pts: Vec<DVec3> = sites
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        if pts.len() < 4 {
            return Ok(all_pairs(pts.len()));
        }
        let t = Triangulation::build(pts, &BuildOptions::default())
            .map_err(|e| CvtError::Triangulation(std::sync::Arc::new(e)))?;
        Ok(t.edges())
    } else {
        use spade::{DelaunayTriangulation, Point2, Triangulation as _};
        let mut dt: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::new();
        let mut handle = Vec::with_capacity(sites.len() / 2);
        for c in sites.chunks_exact(2) {
            let h = dt
                .insert(Point2::new(c[0], c[1]))
                .map_err(|e| CvtError::Triangulation(std::sync::Arc::new(e)))?;
            handle.push(h.index() as u32);
        }
        // spade merges duplicates: map its vertices back to the first site with that index
        let mut site_of = vec![u32::MAX; dt.num_vertices()];
        for (i, &h) in handle.iter().enumerate() {
            if site_of[h as usize] == u32::MAX {
                site_of[h as usize] = i as u32;
            }
        }
        let mut e: Vec<[u32; 2]> = dt
            .undirected_edges()
            .map(|u| {
                let [a, b] = u.vertices().map(|v| site_of[v.fix().index()]);
                [a.min(b), a.max(b)]
            })
            .collect();
        e.sort_unstable();
        Ok(e)
    }
}

fn all_pairs(n: usize) -> Vec<[u32; 2]> {
    let mut e = Vec::new();
    for i in 0..n as u32 {
        for j in i + 1..n as u32 {
            e.push([i, j]);
        }
    }
    e
}

fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The site nearest to `p` by greedy descent on the Delaunay graph `adj` from `start` (on a
/// Delaunay graph a vertex with no neighbour nearer than itself is the nearest site).
fn nearest(sites: &[f64], m: usize, adj: &[Vec<u32>], start: usize, p: &[f64]) -> usize {
    let mut cur = start;
    let mut d = dist2(&sites[m * cur..m * cur + m], p);
    loop {
        let mut best = cur;
        for &w in &adj[cur] {
            let dw = dist2(&sites[m * w as usize..m * w as usize + m], p);
            if dw < d {
                d = dw;
                best = w as usize;
            }
        }
        if best == cur {
            return cur;
        }
        cur = best;
    }
}

/// Adds `count` sites at uniform random points of distinct boundary cells of `x` (thesis
/// 4.1.2), the cells chosen by `how`: random points of the shape are drawn in batches, each is
/// assigned to its nearest site, and the first point to fall in a candidate cell that has not
/// had one yet is kept. When every candidate has had one, the remaining points go to random
/// cells. Returns the clips used (one, for the boundary flags).
fn top_up(
    domain: &dyn Domain,
    x: &mut Vec<f64>,
    count: usize,
    seed: u64,
    how: TopUp,
) -> Result<usize, CvtError> {
    if count == 0 {
        return Ok(0);
    }
    let m = domain.dim().m() as usize;
    let k = x.len() / m;
    let cells = domain.cells(x)?;
    let mut candidate: Vec<bool> = cells.iter().map(|c| c.boundary && c.mass > 0.0).collect();
    if how == TopUp::Largest {
        keep_largest(&mut candidate, &cells, count);
    }
    let mut left = candidate.iter().filter(|&&c| c).count();
    let edges = delaunay_edges(x, m)?;
    let mut adj = vec![Vec::new(); k];
    for [a, b] in edges {
        adj[a as usize].push(b);
        adj[b as usize].push(a);
    }
    let base = x.clone();
    let mut added = 0;
    let mut batch = 0u64;
    let mut s = regularity::rng::SplitMix64::new(seed ^ 0xB0A2_D000);
    while added < count {
        let pts = domain.sample(256.max(4 * count), s.next_u64() ^ batch);
        batch += 1;
        if pts.is_empty() {
            return Err(CvtError::BadSites {
                message: "no random point inside the shape for the top-up".into(),
            });
        }
        let mut start = 0;
        for p in pts.chunks_exact(m) {
            if added == count {
                break;
            }
            let i = nearest(&base, m, &adj, start, p);
            start = i;
            if left == 0 || candidate[i] {
                if candidate[i] {
                    candidate[i] = false;
                    left -= 1;
                }
                x.extend_from_slice(p);
                added += 1;
            }
        }
        if batch > 10_000 {
            return Err(CvtError::BadSites {
                message: format!("the top-up found only {added} of {count} sites"),
            });
        }
    }
    Ok(1)
}

/// Keeps as candidates only the `count` candidate cells of largest mass (ties by index).
fn keep_largest(candidate: &mut [bool], cells: &[cvt_opt::CellMoments], count: usize) {
    let mut idx: Vec<usize> = (0..cells.len()).filter(|&i| candidate[i]).collect();
    idx.sort_by(|&a, &b| cells[b].mass.total_cmp(&cells[a].mass).then(a.cmp(&b)));
    for &i in idx.iter().skip(count) {
        candidate[i] = false;
    }
}

/// The hierarchical CVT of `n` sites in `domain` (thesis chapter 4). `callback` sees every
/// L-BFGS iteration of every level (with the level) and returns `false` to stop.
pub fn hierarchical(
    domain: &dyn Domain,
    n: usize,
    opts: HierOptions,
    mut callback: impl FnMut(usize, &Progress) -> bool,
) -> Result<HierOutcome, CvtError> {
    if n == 0 {
        return Err(CvtError::BadParameter {
            name: "n",
            problem: "a CVT needs at least one site".into(),
        });
    }
    let dim = domain.dim();
    let m = dim.m() as usize;
    let (s, k0, b) = schedule(n, opts.subdivisions, dim);
    let mut levels = Vec::new();
    let mut clips = 0;
    let t0 = Instant::now();
    // level 0
    let init = initial_sites(
        domain,
        k0,
        match opts.start {
            Start::Random => Init::Random,
            Start::Lattice => Init::Lattice,
        },
        opts.seed,
    )?;
    let mut x = init.sites;
    let stop0 = if s == 0 { opts.last } else { opts.coarse };
    let mut out = lbfgs(domain, &x, stop0, |p| callback(0, p))?;
    clips += out.progress.evals;
    levels.push(level_record(
        domain,
        0,
        k0,
        init.n_obtained,
        (0, 0, 0),
        &out,
        out.progress.evals,
        t0.elapsed().as_secs_f64(),
    ));
    for i in 1..=s as usize {
        let tl = Instant::now();
        let target = b[i - 1];
        x = out.sites.clone();
        let k_prev = x.len() / m;
        // subdivision: the midpoints of the Delaunay edges that fall inside
        let mut edges = delaunay_edges(&x, m)?;
        let mut outside = 0;
        let mut mids: Vec<(f64, Vec<f64>)> = Vec::with_capacity(edges.len());
        for [a, c] in edges.drain(..) {
            let (pa, pc) = (
                &x[m * a as usize..m * a as usize + m],
                &x[m * c as usize..m * c as usize + m],
            );
            let mid: Vec<f64> = pa.iter().zip(pc).map(|(u, v)| 0.5 * (u + v)).collect();
            if domain.contains(&mid) {
                mids.push((dist2(pa, pc), mid));
            } else {
                outside += 1;
            }
        }
        let mut dropped = 0;
        if k_prev + mids.len() > target {
            // keep the shortest edges' midpoints (stable order: by length, then position)
            mids.sort_by(|p, q| p.0.total_cmp(&q.0));
            dropped = k_prev + mids.len() - target.max(k_prev);
            mids.truncate(mids.len() - dropped);
        }
        for (_, mid) in &mids {
            x.extend_from_slice(mid);
        }
        let k_i = x.len() / m;
        let added = target.saturating_sub(k_i);
        let mut level_clips = top_up(
            domain,
            &mut x,
            added,
            opts.seed.wrapping_add(i as u64),
            opts.top_up,
        )?;
        let stop = if i == s as usize {
            opts.last
        } else {
            opts.coarse
        };
        out = lbfgs(domain, &x, stop, |p| callback(i, p))?;
        level_clips += out.progress.evals;
        clips += level_clips;
        levels.push(level_record(
            domain,
            i,
            target,
            k_i,
            (added, dropped, outside),
            &out,
            level_clips,
            tl.elapsed().as_secs_f64(),
        ));
    }
    Ok(HierOutcome {
        outcome: out,
        levels,
        subdivisions: s,
        clips,
    })
}

fn level_record(
    domain: &dyn Domain,
    level: usize,
    target: usize,
    subdivided: usize,
    (added, dropped, outside): (usize, usize, usize),
    out: &Outcome,
    clips: usize,
    seconds: f64,
) -> Level {
    let gs: Vec<f64> = out.eval.cells.iter().map(|c| c.g).collect();
    Level {
        level,
        target,
        subdivided,
        added,
        dropped,
        outside,
        iterations: out.progress.iter,
        clips,
        energy: out.eval.energy,
        rel_error: out.progress.rel_error,
        criteria: Criteria::of(&gs, domain.dim()),
        seconds,
        sites: out.sites.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(mass: f64, boundary: bool) -> cvt_opt::CellMoments {
        cvt_opt::CellMoments {
            mass,
            centroid: DVec3::ZERO,
            polar: 0.0,
            g: f64::NAN,
            boundary,
        }
    }

    #[test]
    fn keep_largest_keeps_the_largest_candidates_ties_by_index() {
        let cells = [
            cell(1.0, true),
            cell(5.0, false), // interior: never a candidate
            cell(3.0, true),
            cell(3.0, true),
            cell(0.5, true),
        ];
        let mut cand: Vec<bool> = cells.iter().map(|c| c.boundary).collect();
        keep_largest(&mut cand, &cells, 2);
        assert_eq!(cand, [false, false, true, true, false]);
        let mut cand: Vec<bool> = cells.iter().map(|c| c.boundary).collect();
        keep_largest(&mut cand, &cells, 10);
        assert_eq!(cand, [true, false, true, true, true]);
    }
}
