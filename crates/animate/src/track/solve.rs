//! The Levenberg-Marquardt solve of one frame (thesis eq. 6.1 with eqs. 6.4 and 6.9): sparse
//! normal equations over the frame's pose and the window's mean pose, factored by faer's sparse
//! Cholesky.
//!
//! Unknowns: `12 K` increments, one se(3) block `(ω, v)` per patch for the frame (block `k`) and
//! for the mean pose (block `K + k`), about the patch's current centre `c_k`: the point
//! `y = T_k(x)` moves by `ω × (y - c_k) + v`. The normal matrix is block-sparse: a 6×6 block per
//! patch, per neighbouring pair and between a patch's frame and mean blocks; its pattern depends
//! only on the patch graph, so [`System::new`] analyses it once.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Mat, Side};
use glam::{DMat3, DQuat, DVec3};
use std::collections::HashMap;

use super::associate::{self, Assoc, Index};
use super::prior::{self, PairPoints, Targets};
use super::{Sample, TrackError, Tracker};
use crate::Rigid;

/// Least Levenberg-Marquardt damping of the mean pose's blocks.
const MEAN_DAMPING: f64 = 1e-6;

/// A 3×6 Jacobian (rows: x, y, z of a residual; columns: `ω`, `v`).
type Jac = [[f64; 6]; 3];

/// `d(ω × a + v) / d(ω, v)`.
fn jac(a: DVec3) -> Jac {
    [
        [0.0, a.z, -a.y, 1.0, 0.0, 0.0],
        [-a.z, 0.0, a.x, 0.0, 1.0, 0.0],
        [a.y, -a.x, 0.0, 0.0, 0.0, 1.0],
    ]
}

/// `m · j`.
fn mul(m: DMat3, j: &Jac) -> Jac {
    let mut out = [[0.0; 6]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|i| m.col(i)[r] * j[i][c]).sum();
        }
    }
    out
}

/// The residual `r` projected on the normal `n` (`n nᵀ r`, point-to-plane) or `r` itself for
/// `n = 0` (point-to-point).
fn plane(n: DVec3, r: DVec3) -> DVec3 {
    if n == DVec3::ZERO {
        r
    } else {
        n * n.dot(r)
    }
}

/// `-j`.
fn neg(j: &Jac) -> Jac {
    j.map(|row| row.map(|v| -v))
}

/// The pattern of the normal matrix (lower triangle, column-major) and its symbolic Cholesky.
#[derive(Debug)]
pub struct System {
    /// Number of 6×6 block rows (`2 K`).
    blocks: usize,
    pattern: SymbolicSparseColMat<usize>,
    symbolic: SymbolicLlt<usize>,
    /// Per stored block `(I >= J)`: for each of its 6 columns, the value index of its first
    /// stored entry; and whether it is diagonal (only `a >= b` stored).
    start: Vec<[usize; 6]>,
    diagonal: Vec<bool>,
    /// The stored block of each diagonal block.
    diag_slot: Vec<u32>,
    /// Per neighbour pair, the slots among its blocks `[k, l, K + k, K + l]`.
    pair_slots: Vec<[[u32; 4]; 4]>,
}

impl System {
    /// The pattern for `k` patches and the neighbour pairs `pairs`, and its symbolic
    /// factorization (AMD ordering).
    pub fn new(k: usize, pairs: &[PairPoints]) -> Result<System, TrackError> {
        let blocks = 2 * k;
        let mut cols: Vec<Vec<u32>> = (0..blocks as u32).map(|i| vec![i]).collect();
        let mut link = |a: u32, b: u32| {
            let (i, j) = (a.max(b), a.min(b));
            cols[j as usize].push(i);
        };
        for i in 0..k as u32 {
            link(i, k as u32 + i);
        }
        for p in pairs {
            let ids = pair_ids(k, p);
            for a in 0..4 {
                for b in 0..a {
                    link(ids[a], ids[b]);
                }
            }
        }
        for c in cols.iter_mut() {
            c.sort_unstable();
            c.dedup();
        }
        let (pattern, start, diagonal, slot) = scalar_pattern(&cols);
        let symbolic = SymbolicLlt::try_new(pattern.as_ref(), Side::Lower).map_err(|e| {
            TrackError::Factorization {
                frame: None,
                detail: format!("{e:?}"),
            }
        })?;
        let pair_slots = pairs
            .iter()
            .map(|p| {
                let ids = pair_ids(k, p);
                let mut s = [[0u32; 4]; 4];
                for a in 0..4 {
                    for b in 0..4 {
                        s[a][b] = slot[&(ids[a].max(ids[b]), ids[a].min(ids[b]))];
                    }
                }
                s
            })
            .collect();
        let diag_slot = (0..blocks as u32).map(|i| slot[&(i, i)]).collect();
        Ok(System {
            blocks,
            diag_slot,
            pattern,
            symbolic,
            start,
            diagonal,
            pair_slots,
        })
    }

    /// Solves `(H + μ (diag H + τ)) δ = -g` for the assembled `normal`; `τ` is `1e-9` of the
    /// largest diagonal entry (so that blocks no term constrains stay invertible).
    fn solve(&self, normal: &Normal, mu: f64, frame: usize) -> Result<Vec<f64>, TrackError> {
        let mut values = vec![0f64; self.pattern.row_idx().len()];
        for (s, block) in normal.blocks.iter().enumerate() {
            for b in 0..6 {
                let a0 = if self.diagonal[s] { b } else { 0 };
                for a in a0..6 {
                    values[self.start[s][b] + a - a0] = block[6 * a + b];
                }
            }
        }
        let n = 6 * self.blocks;
        let diag: Vec<usize> = (0..n)
            .map(|c| self.pattern.col_ptr()[c])
            .collect::<Vec<_>>();
        let tau = 1e-9 * diag.iter().map(|&i| values[i]).fold(0.0, f64::max);
        let tau = if tau > 0.0 { tau } else { 1e-300 };
        for (c, &i) in diag.iter().enumerate() {
            // the mean pose is defined up to a common rigid motion (a null space of H): its
            // blocks keep a least damping, which changes no fixed point
            let m = if c >= n / 2 { mu.max(MEAN_DAMPING) } else { mu };
            values[i] += m * (values[i] + tau);
        }
        let mat = SparseColMatRef::new(self.pattern.as_ref(), &values);
        let llt =
            Llt::try_new_with_symbolic(self.symbolic.clone(), mat, Side::Lower).map_err(|e| {
                TrackError::Factorization {
                    frame: Some(frame),
                    detail: format!("{e:?}"),
                }
            })?;
        let mut rhs = Mat::<f64>::from_fn(n, 1, |i, _| -normal.g[i]);
        llt.solve_in_place(rhs.as_mut());
        let delta: Vec<f64> = (0..n).map(|i| rhs[(i, 0)]).collect();
        if delta.iter().all(|d| d.is_finite()) {
            Ok(delta)
        } else {
            Err(TrackError::Factorization {
                frame: Some(frame),
                detail: "non-finite solution".into(),
            })
        }
    }
}

/// The scalar pattern, each stored block's column starts and diagonal flag, and the slot of each
/// block pair.
type Pattern = (
    SymbolicSparseColMat<usize>,
    Vec<[usize; 6]>,
    Vec<bool>,
    HashMap<(u32, u32), u32>,
);

/// The blocks `[k, l, K + k, K + l]` of a pair: frame k, frame l, mean k, mean l.
fn pair_ids(k: usize, p: &PairPoints) -> [u32; 4] {
    [p.k, p.l, k as u32 + p.k, k as u32 + p.l]
}

/// The scalar CSC pattern (lower triangle) of block columns `cols` (each the sorted block rows
/// `>=` its column, the diagonal first), with each stored block's column starts, diagonal flag
/// and slot map.
fn scalar_pattern(cols: &[Vec<u32>]) -> Pattern {
    let mut slot = HashMap::new();
    let (mut start, mut diagonal) = (Vec::new(), Vec::new());
    for (j, rows) in cols.iter().enumerate() {
        for &i in rows {
            slot.insert((i, j as u32), start.len() as u32);
            start.push([0usize; 6]);
            diagonal.push(i as usize == j);
        }
    }
    let mut col_ptr = vec![0usize];
    let mut row_idx = Vec::new();
    for (j, rows) in cols.iter().enumerate() {
        for b in 0..6 {
            for &i in rows {
                let s = slot[&(i, j as u32)] as usize;
                start[s][b] = row_idx.len();
                let a0 = if i as usize == j { b } else { 0 };
                row_idx.extend((a0..6).map(|a| 6 * i as usize + a));
            }
            col_ptr.push(row_idx.len());
        }
    }
    let n = 6 * cols.len();
    let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    (pattern, start, diagonal, slot)
}

/// Assembled normal equations: `JᵀWJ` per stored block (row-major 6×6) and `JᵀWr`.
struct Normal {
    blocks: Vec<[f64; 36]>,
    g: Vec<f64>,
}

impl Normal {
    fn new(system: &System) -> Normal {
        Normal {
            blocks: vec![[0.0; 36]; system.start.len()],
            g: vec![0.0; 6 * system.blocks],
        }
    }

    /// Adds `w ‖r + Σ_a J_a δ_{ids[a]}‖²`'s Gauss-Newton terms; `slot(a, b)` is the stored block
    /// of `(ids[a], ids[b])`.
    fn add(
        &mut self,
        ids: &[u32],
        jacs: &[Jac],
        r: DVec3,
        w: f64,
        slot: impl Fn(usize, usize) -> u32,
    ) {
        for a in 0..ids.len() {
            let ja = &jacs[a];
            let ga = &mut self.g[6 * ids[a] as usize..6 * ids[a] as usize + 6];
            for (c, g) in ga.iter_mut().enumerate() {
                *g += w * (ja[0][c] * r.x + ja[1][c] * r.y + ja[2][c] * r.z);
            }
            for b in 0..ids.len() {
                if ids[a] < ids[b] {
                    continue;
                }
                let jb = &jacs[b];
                let block = &mut self.blocks[slot(a, b) as usize];
                for x in 0..6 {
                    for y in 0..6 {
                        block[6 * x + y] +=
                            w * (ja[0][x] * jb[0][y] + ja[1][x] * jb[1][y] + ja[2][x] * jb[2][y]);
                    }
                }
            }
        }
    }
}

/// One frame's least-squares problem with fixed associations and targets.
struct Problem<'a> {
    tracker: &'a Tracker,
    assoc: &'a [Assoc],
    targets: &'a Targets,
    /// Normalisations: `1 / #associations` and `λ / Σ_pairs |P_k ∪ P_l|`.
    c_data: f64,
    c_prior: f64,
}

impl Problem<'_> {
    /// The energy `E_data + λ E_prior` (normalised) at `(pose, mean)`.
    fn energy(&self, pose: &[Rigid], mean: &[Rigid]) -> f64 {
        let t = &self.tracker.template;
        let data: f64 = self
            .assoc
            .iter()
            .map(|a| {
                let k = t.patch[a.q as usize] as usize;
                a.w * plane(a.n, pose[k].apply(t.samples[a.q as usize].p) - a.y).length_squared()
            })
            .sum();
        let mut prior_sum = 0.0;
        for (p, a) in self.tracker.pairs.iter().zip(&self.targets.a) {
            for j in 0..6 {
                let (rho, _, _) = prior::current_term(pose, mean, p, j);
                let (sig, _) = prior::fixed_term(mean, p, a[j], j);
                prior_sum +=
                    p.w * (rho.length_squared() + self.targets.weight * sig.length_squared());
            }
        }
        self.c_data * data + self.c_prior * prior_sum
    }

    /// The Gauss-Newton normal equations at `(pose, mean)`.
    fn assemble(&self, pose: &[Rigid], mean: &[Rigid]) -> Normal {
        let tr = self.tracker;
        let sys = &tr.system;
        let k = tr.template.patches;
        let mut normal = Normal::new(sys);
        let c_now: Vec<DVec3> = pose
            .iter()
            .zip(&tr.centres)
            .map(|(t, c)| t.apply(*c))
            .collect();
        let c_mean: Vec<DVec3> = mean
            .iter()
            .zip(&tr.centres)
            .map(|(t, c)| t.apply(*c))
            .collect();
        for a in self.assoc {
            let q = a.q as usize;
            let kq = tr.template.patch[q];
            let y = pose[kq as usize].apply(tr.template.samples[q].p);
            let s = sys.diag_slot[kq as usize];
            let mut j = jac(y - c_now[kq as usize]);
            if a.n != DVec3::ZERO {
                j = mul(DMat3::from_cols(a.n * a.n.x, a.n * a.n.y, a.n * a.n.z), &j);
            }
            normal.add(
                &[kq],
                &[j],
                plane(a.n, y - a.y),
                self.c_data * a.w,
                |_, _| s,
            );
        }
        for (pi, (p, a)) in tr.pairs.iter().zip(&self.targets.a).enumerate() {
            let ids = pair_ids(k, p);
            let slots = &sys.pair_slots[pi];
            let (kk, ll) = (p.k as usize, p.l as usize);
            let q = DMat3::from_quat(pose[ll].rot) * DMat3::from_quat(mean[ll].rot).transpose();
            for j in 0..6 {
                let (rho, y, yb) = prior::current_term(pose, mean, p, j);
                let jm_k = jac(yb - c_mean[kk]);
                let jm_l = jac(yb - c_mean[ll]);
                let jacs = [
                    jac(y - c_now[kk]),
                    neg(&jac(y - c_now[ll])),
                    neg(&mul(q, &jm_k)),
                    mul(q, &jm_l),
                ];
                normal.add(&ids, &jacs, rho, self.c_prior * p.w, |x, y| slots[x][y]);
                let (sig, _) = prior::fixed_term(mean, p, a[j], j);
                let w = self.c_prior * p.w * self.targets.weight;
                normal.add(&ids[2..], &[jm_k, neg(&jm_l)], sig, w, |x, y| {
                    slots[x + 2][y + 2]
                });
            }
        }
        normal
    }
}

/// `E_k ∘ T_k` for the increments `delta` (block `k` at `6 k`) about the centres `c`:
/// `E_k(y) = exp(ω)(y - c_k) + c_k + v`.
fn step(pose: &[Rigid], centres: &[DVec3], delta: &[f64]) -> Vec<Rigid> {
    pose.iter()
        .enumerate()
        .map(|(k, t)| {
            let d = &delta[6 * k..6 * k + 6];
            let c = t.apply(centres[k]);
            let rot = DQuat::from_scaled_axis(DVec3::new(d[0], d[1], d[2]));
            let e = Rigid::new(rot, c - rot * c + DVec3::new(d[3], d[4], d[5]));
            let out = e.compose(t);
            Rigid::new(out.rot.normalize(), out.trans)
        })
        .collect()
}

/// The largest move of a patch's points by the increments: `|ω| r_k + |v|` over all blocks.
fn step_size(delta: &[f64], radii: &[f64]) -> f64 {
    let k = radii.len();
    (0..2 * k)
        .map(|b| {
            let d = &delta[6 * b..6 * b + 6];
            let w = DVec3::new(d[0], d[1], d[2]).length();
            let v = DVec3::new(d[3], d[4], d[5]).length();
            w * radii[b % k] + v
        })
        .fold(0.0, f64::max)
}

/// Tracks one frame from the tracker's current pose and mean pose: outer iterations of
/// re-association and one accepted Levenberg-Marquardt step each, the prior's weight (on the
/// first frame only) annealed from [`TrackOptions::stiffness`] down to [`TrackOptions::prior_weight`] (halved whenever a
/// step moves no point more than [`TrackOptions::anneal_step`]). Returns the frame's pose and
/// the new mean pose.
pub fn track_frame(
    tr: &Tracker,
    observed: &[Sample],
) -> Result<(Vec<Rigid>, Vec<Rigid>), TrackError> {
    let opts = &tr.options;
    let obs_index = Index::new(observed);
    let targets = prior::targets(&tr.pairs, tr.history.iter(), opts.identity_weight);
    let pair_points: f64 = tr.pairs.iter().map(|p| 6.0 * p.w).sum();
    let (mut pose, mut mean) = (tr.start_pose(), tr.mean.clone());
    let mut mu = 1e-4;
    let mut stiffness = if tr.frame == 0 {
        opts.stiffness.max(opts.prior_weight)
    } else {
        opts.prior_weight
    };
    for _ in 0..opts.max_iterations {
        let now = associate::transformed(&tr.template.samples, &tr.template.patch, &pose);
        let assoc = associate::associate(&now, observed, &obs_index, opts);
        if assoc.is_empty() {
            return Err(TrackError::NoAssociation { frame: tr.frame });
        }
        let problem = Problem {
            tracker: tr,
            assoc: &assoc,
            targets: &targets,
            c_data: 1.0 / assoc.len() as f64,
            c_prior: if pair_points > 0.0 {
                stiffness / pair_points
            } else {
                0.0
            },
        };
        let normal = problem.assemble(&pose, &mean);
        let e0 = problem.energy(&pose, &mean);
        let mut moved = 0.0;
        for _ in 0..16 {
            let delta = tr.system.solve(&normal, mu, tr.frame)?;
            let size = step_size(&delta, &tr.radii);
            let p1 = step(&pose, &tr.centres, &delta[..6 * tr.template.patches]);
            let m1 = step(&mean, &tr.centres, &delta[6 * tr.template.patches..]);
            if size <= opts.tolerance || problem.energy(&p1, &m1) <= e0 {
                pose = p1;
                mean = m1;
                mu = (mu / 3.0).max(1e-12);
                moved = size;
                break;
            }
            mu *= 4.0;
        }
        if moved <= opts.tolerance && stiffness <= opts.prior_weight {
            break;
        }
        if moved <= opts.anneal_step {
            stiffness = (0.5 * stiffness).max(opts.prior_weight);
        }
    }
    Ok((pose, mean))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::synthetic::{ellipsoid_samples, nearest_centre_template};
    use crate::track::TrackOptions;
    use geometry::rng::SplitMix64;

    fn random_pose(k: usize, rng: &mut SplitMix64, s: f64) -> Vec<Rigid> {
        (0..k)
            .map(|_| {
                Rigid::new(
                    DQuat::from_scaled_axis(rng.direction() * s),
                    rng.direction() * s,
                )
            })
            .collect()
    }

    /// The assembled gradient `JᵀWr` is half the finite-difference gradient of the energy, for
    /// the data term and both prior terms, frame and mean blocks.
    #[test]
    fn gradient_matches_finite_differences() {
        let t = nearest_centre_template(
            ellipsoid_samples(DVec3::new(2.0, 1.0, 1.0), 60, 60, 1),
            5,
            0.5,
            2,
        );
        let mut tr = Tracker::new(t, TrackOptions::default()).unwrap();
        let mut rng = SplitMix64::new(9);
        let k = tr.template.patches;
        tr.history.push_back(random_pose(k, &mut rng, 0.2));
        let pose = random_pose(k, &mut rng, 0.3);
        let mean = random_pose(k, &mut rng, 0.3);
        let assoc: Vec<Assoc> = (0..40)
            .map(|i| Assoc {
                q: (i * 3) as u32,
                y: rng.direction(),
                n: if i % 2 == 0 {
                    rng.direction()
                } else {
                    DVec3::ZERO
                },
                w: 0.5 + rng.f64(),
            })
            .collect();
        let targets = prior::targets(&tr.pairs, tr.history.iter(), 0.7);
        let problem = Problem {
            tracker: &tr,
            assoc: &assoc,
            targets: &targets,
            c_data: 0.3,
            c_prior: 2.0,
        };
        let normal = problem.assemble(&pose, &mean);
        let h = 1e-6;
        for i in 0..12 * k {
            let at = |s: f64| {
                let mut d = vec![0.0; 12 * k];
                d[i] = s;
                let p = step(&pose, &tr.centres, &d[..6 * k]);
                let m = step(&mean, &tr.centres, &d[6 * k..]);
                problem.energy(&p, &m)
            };
            let fd = (at(h) - at(-h)) / (2.0 * h);
            let g = 2.0 * normal.g[i];
            assert!(
                (fd - g).abs() < 1e-5 * fd.abs().max(1.0),
                "unknown {i}: {fd} vs {g}"
            );
        }
    }
}
