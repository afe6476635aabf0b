//! The pose prior (thesis eqs. 6.5-6.9): the pose distance over neighbouring patch pairs and the
//! window's mean pose.
//!
//! `D_kl(T^i, T^j) = Σ_{q ∈ P_k ∪ P_l} ‖T^i_{k-l}(x_q) - T^j_{k-l}(x_q)‖²` (eq. 6.6) with
//! `T_{k-l} = T_l^{-1} ∘ T_k`. Every summand is the squared norm of an affine function of `x_q`
//! (for any poses, and so are its derivatives along pose increments), hence the sum depends on
//! the points only through their count, sum and second moment: [`PairPoints`] replaces
//! `P_k ∪ P_l` by six weighted points with the same three moments (`μ ± √(3 λ_i) e_i` for the
//! eigenpairs `(λ_i, e_i)` of the covariance), which gives the same energy, gradient and
//! Gauss-Newton matrix in O(1) per pair.
//!
//! The frames of the window other than the current one are fixed, so their terms
//! `Σ_s ‖A_s - B‖²` (with `A_s = T^s_{k-l}(z)`, `B = T̄_{k-l}(z)`) and the identity term
//! `μ_id ‖z - B‖²` (eq. 6.8) collapse into `(n + μ_id) ‖Ā - B‖²` plus a constant, `Ā` their
//! weighted mean ([`Targets`]).

use glam::DVec3;

use super::Template;
use crate::Rigid;

/// Each patch's centre (mean of its samples) and radius (largest distance from the centre to
/// one of its samples).
pub fn centres(t: &Template) -> (Vec<DVec3>, Vec<f64>) {
    let mut sum = vec![DVec3::ZERO; t.patches];
    let mut count = vec![0usize; t.patches];
    for (s, &k) in t.samples.iter().zip(&t.patch) {
        sum[k as usize] += s.p;
        count[k as usize] += 1;
    }
    let centres: Vec<DVec3> = sum
        .iter()
        .zip(&count)
        .map(|(s, &n)| *s / n.max(1) as f64)
        .collect();
    let mut radii = vec![0f64; t.patches];
    for (s, &k) in t.samples.iter().zip(&t.patch) {
        let r = (s.p - centres[k as usize]).length();
        radii[k as usize] = radii[k as usize].max(r);
    }
    (centres, radii)
}

/// The six weighted points standing for `P_k ∪ P_l` in eq. 6.6 (same count, mean and
/// covariance).
#[derive(Clone, Debug, PartialEq)]
pub struct PairPoints {
    /// The pair `(k, l)`, `k < l`.
    pub k: u32,
    /// The second patch.
    pub l: u32,
    /// The points, in template coordinates.
    pub z: [DVec3; 6],
    /// The weight of each point: `|P_k ∪ P_l| / 6`.
    pub w: f64,
}

/// The neighbour pairs, each once (`k < l`, sorted), with their equivalent point sets.
pub fn pair_points(t: &Template) -> Vec<PairPoints> {
    let mut pairs: Vec<(u32, u32)> = t
        .neighbours
        .iter()
        .map(|&[a, b]| (a.min(b), a.max(b)))
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    let mut members: Vec<Vec<DVec3>> = vec![Vec::new(); t.patches];
    for (s, &k) in t.samples.iter().zip(&t.patch) {
        members[k as usize].push(s.p);
    }
    pairs
        .iter()
        .map(|&(k, l)| {
            let pts = members[k as usize].iter().chain(&members[l as usize]);
            let (n, z) = equivalent_points(pts);
            PairPoints {
                k,
                l,
                z,
                w: n as f64 / 6.0,
            }
        })
        .collect()
}

/// Six points of equal weight with the mean and covariance of `pts`; returns the count too.
fn equivalent_points<'a>(pts: impl Iterator<Item = &'a DVec3> + Clone) -> (usize, [DVec3; 6]) {
    let n = pts.clone().count();
    let mean = pts.clone().fold(DVec3::ZERO, |a, p| a + *p) / n as f64;
    let mut c = [[0f64; 3]; 3];
    for p in pts {
        let d = *p - mean;
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] += d[i] * d[j];
            }
        }
    }
    for row in c.iter_mut() {
        for v in row.iter_mut() {
            *v /= n as f64;
        }
    }
    let (vals, vecs) = sym_eigen3(c);
    let mut z = [mean; 6];
    for i in 0..3 {
        let a = (3.0 * vals[i].max(0.0)).sqrt();
        z[2 * i] = mean + a * vecs[i];
        z[2 * i + 1] = mean - a * vecs[i];
    }
    (n, z)
}

/// Eigenvalues and unit eigenvectors of a symmetric 3×3 matrix by cyclic Jacobi rotations.
pub fn sym_eigen3(mut a: [[f64; 3]; 3]) -> ([f64; 3], [DVec3; 3]) {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..50 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        let scale = a[0][0].abs() + a[1][1].abs() + a[2][2].abs();
        if off <= 1e-18 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A <- Jᵀ A J with J the rotation in the (p, q) plane
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in v.iter_mut() {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let vals = [a[0][0], a[1][1], a[2][2]];
    let vecs = [0, 1, 2].map(|i| DVec3::new(v[0][i], v[1][i], v[2][i]));
    (vals, vecs)
}

/// The fixed part of the prior for one frame: per pair and point, the weighted mean `Ā` of the
/// window's other frames' relative images `T^s_{k-l}(z)` and of `z` itself (weight `μ_id`), and
/// the total weight `n + μ_id`.
#[derive(Clone, Debug, PartialEq)]
pub struct Targets {
    /// `Ā` per pair and point.
    pub a: Vec<[DVec3; 6]>,
    /// `n + μ_id`.
    pub weight: f64,
}

/// `T_l^{-1}(T_k(z))`: the relative image of eq. 6.6.
pub fn relative(pose: &[Rigid], k: u32, l: u32, z: DVec3) -> DVec3 {
    pose[l as usize].inverse().apply(pose[k as usize].apply(z))
}

/// The targets of the fixed frames `history` and of the identity (weight `identity`).
pub fn targets<'a>(
    pairs: &[PairPoints],
    history: impl Iterator<Item = &'a Vec<Rigid>> + Clone,
    identity: f64,
) -> Targets {
    let n = history.clone().count() as f64;
    let weight = n + identity;
    let a = pairs
        .iter()
        .map(|p| {
            p.z.map(|z| {
                let sum = history
                    .clone()
                    .fold(DVec3::ZERO, |acc, pose| acc + relative(pose, p.k, p.l, z));
                (sum + identity * z) / weight
            })
        })
        .collect();
    Targets { a, weight }
}

/// The current frame's term of pair `p`, point `j`, in the frame's world coordinates:
/// `ρ = P_k(z) - P_l(M_l^{-1}(M_k(z)))` (norm `‖P_{k-l}(z) - M_{k-l}(z)‖`), with `P` the frame's
/// pose and `M` the mean pose. Returns `ρ`, `y = P_k(z)` and `ȳ = M_k(z)` (the points where the
/// Jacobians are taken).
pub fn current_term(
    pose: &[Rigid],
    mean: &[Rigid],
    p: &PairPoints,
    j: usize,
) -> (DVec3, DVec3, DVec3) {
    let z = p.z[j];
    let y = pose[p.k as usize].apply(z);
    let yb = mean[p.k as usize].apply(z);
    let b = mean[p.l as usize].inverse().apply(yb);
    (y - pose[p.l as usize].apply(b), y, yb)
}

/// The fixed frames' and identity term of pair `p`, point `j`, in the mean pose's coordinates:
/// `σ = M_k(z) - M_l(Ā)` (norm `‖M_{k-l}(z) - Ā‖`). Returns `σ` and `ȳ = M_k(z)`.
pub fn fixed_term(mean: &[Rigid], p: &PairPoints, a: DVec3, j: usize) -> (DVec3, DVec3) {
    let yb = mean[p.k as usize].apply(p.z[j]);
    (yb - mean[p.l as usize].apply(a), yb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::rng::SplitMix64;

    #[test]
    fn equivalent_points_keep_the_moments() {
        let mut rng = SplitMix64::new(3);
        let pts: Vec<DVec3> = (0..50)
            .map(|_| rng.in_box(DVec3::new(-1.0, -0.2, 0.0), DVec3::new(2.0, 0.3, 0.5)))
            .collect();
        let (n, z) = equivalent_points(pts.iter());
        assert_eq!(n, 50);
        let w = n as f64 / 6.0;
        let m1: DVec3 = pts.iter().copied().sum();
        let z1: DVec3 = z.iter().map(|p| *p * w).sum();
        assert!((m1 - z1).length() < 1e-12, "{m1} {z1}");
        for i in 0..3 {
            for j in 0..3 {
                let a: f64 = pts.iter().map(|p| p[i] * p[j]).sum();
                let b: f64 = z.iter().map(|p| w * p[i] * p[j]).sum();
                assert!((a - b).abs() < 1e-11 * a.abs().max(1.0), "{i}{j}: {a} {b}");
            }
        }
    }

    #[test]
    fn jacobi_diagonalises() {
        let a = [[2.0, 0.5, -0.3], [0.5, 1.0, 0.2], [-0.3, 0.2, 0.7]];
        let (vals, vecs) = sym_eigen3(a);
        for i in 0..3 {
            let v = vecs[i];
            let av = DVec3::new(
                a[0][0] * v.x + a[0][1] * v.y + a[0][2] * v.z,
                a[1][0] * v.x + a[1][1] * v.y + a[1][2] * v.z,
                a[2][0] * v.x + a[2][1] * v.y + a[2][2] * v.z,
            );
            assert!((av - vals[i] * v).length() < 1e-13);
            assert!((v.length() - 1.0).abs() < 1e-13);
        }
    }
}
