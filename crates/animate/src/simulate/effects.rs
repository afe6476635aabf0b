//! When an effect releases a cell from its recall force (thesis 6.2.7.1): each rule is a
//! function of the library; [`super::world::Simulation`] carries out its decisions.

use faer::{Col, Mat, Side};
use tessellation::Adjacency;

/// Morphological erosion (6.2.7.1.3, Figure 6.4): cell `i` is released at
/// `start + rate · depth[i]`, with `depth[i]` its template centroid's distance to the template's
/// surface (computed once, on the template): the outer cells first, the core last.
#[derive(Clone, Debug)]
pub struct Erosion {
    release_at: Vec<f64>,
}

impl Erosion {
    /// The schedule of cells of depths `depth` (length units), released from `start` at `rate`
    /// seconds per length unit.
    pub fn new(depth: &[f64], start: f64, rate: f64) -> Erosion {
        Erosion {
            release_at: depth.iter().map(|d| start + rate * d.max(0.0)).collect(),
        }
    }

    /// The time cell `i` is released.
    pub fn release_time(&self, i: usize) -> f64 {
        self.release_at[i]
    }

    /// The cells due by time `t` that are not yet `released`.
    pub fn due(&self, t: f64, released: impl Fn(usize) -> bool) -> Vec<usize> {
        (0..self.release_at.len())
            .filter(|&i| self.release_at[i] <= t && !released(i))
            .collect()
    }
}

/// Rupture under collisions (6.2.7.1.1, Figure 6.8): a held cell whose recall force exceeds
/// `threshold` times its weight `m |g|` is released (the collision pushed it far from its
/// acquired pose). Relative to the weight so that one threshold serves cells of every size.
pub fn ruptured(recall: f64, mass: f64, gravity: f64, threshold: f64) -> bool {
    recall > threshold * mass * gravity
}

/// Heat diffusion on the cell graph (6.2.7.1.2, Figure 6.7): temperatures
/// `F_t = exp(-t κ L) F_0` with `L` the combinatorial Laplacian of the cell adjacency
/// (`L = D - A`, each adjacent pair once), by the spectral decomposition `L = U Λ Uᵀ` (faer's self-adjoint
/// eigensolver, once): `F_t = U exp(-t κ Λ) Uᵀ F_0`. Cells of different connected components
/// exchange no heat (their rows of `L` do not meet). Cost: one dense `n × n` decomposition,
/// `O(n³)` (5000 cells: about a minute on this 2-core machine, decision 0017), then `O(n²)` a
/// time.
pub struct Heat {
    u: Mat<f64>,
    lambda: Vec<f64>,
    /// `Uᵀ F_0`.
    coefficients: Vec<f64>,
    diffusivity: f64,
}

impl Heat {
    /// The diffusion of the initial temperatures `initial` (one per cell) over `adjacency` at
    /// `diffusivity` (per second). `None` when the eigensolver fails or the lengths differ.
    pub fn new(adjacency: &Adjacency, initial: &[f64], diffusivity: f64) -> Option<Heat> {
        let n = adjacency.len();
        if initial.len() != n {
            return None;
        }
        let mut laplacian = Mat::<f64>::zeros(n, n);
        for [i, j] in adjacency.pairs() {
            let (i, j) = (i as usize, j as usize);
            laplacian[(i, j)] = -1.0;
            laplacian[(j, i)] = -1.0;
            laplacian[(i, i)] += 1.0;
            laplacian[(j, j)] += 1.0;
        }
        let evd = laplacian.self_adjoint_eigen(Side::Lower).ok()?;
        let u = evd.U().to_owned();
        let lambda: Vec<f64> = (0..n).map(|k| evd.S()[k].max(0.0)).collect();
        let f0 = Col::<f64>::from_fn(n, |i| initial[i]);
        let c = u.transpose() * &f0;
        let coefficients = (0..n).map(|k| c[k]).collect();
        Some(Heat {
            u,
            lambda,
            coefficients,
            diffusivity,
        })
    }

    /// The temperatures at time `t`.
    pub fn at(&self, t: f64) -> Vec<f64> {
        let n = self.lambda.len();
        let decayed = Col::<f64>::from_fn(n, |k| {
            self.coefficients[k] * (-t * self.diffusivity * self.lambda[k]).exp()
        });
        let f = &self.u * &decayed;
        (0..n).map(|i| f[i]).collect()
    }

    /// The cells hotter than `threshold` at time `t`.
    pub fn hot(&self, t: f64, threshold: f64) -> Vec<usize> {
        self.at(t)
            .iter()
            .enumerate()
            .filter(|(_, &f)| f > threshold)
            .map(|(i, _)| i)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path of `n` cells, and a separate pair.
    fn path_and_pair(n: usize) -> Adjacency {
        let mut lists: Vec<Vec<u32>> = (0..n)
            .map(|i| {
                let mut l = Vec::new();
                if i > 0 {
                    l.push(i as u32 - 1);
                }
                if i + 1 < n {
                    l.push(i as u32 + 1);
                }
                l
            })
            .collect();
        lists.push(vec![n as u32 + 1]);
        lists.push(vec![n as u32]);
        Adjacency::from_lists(lists)
    }

    #[test]
    fn heat_spreads_along_a_component_keeps_its_total_and_not_across() {
        let adj = path_and_pair(6);
        let mut f0 = vec![0.0; 8];
        f0[0] = 1.0;
        f0[6] = 0.5;
        let heat = Heat::new(&adj, &f0, 1.0).unwrap();
        let at0 = heat.at(0.0);
        for (a, b) in at0.iter().zip(&f0) {
            assert!((a - b).abs() < 1e-12);
        }
        let later = heat.at(0.5);
        // conserved per component, monotone along the path from the hot end
        let path: f64 = later[..6].iter().sum();
        assert!((path - 1.0).abs() < 1e-12, "{path}");
        assert!((later[6] + later[7] - 0.5).abs() < 1e-12);
        assert!(later.windows(2).take(5).all(|w| w[0] > w[1]), "{later:?}");
        // the pair equalises at 0.25 each, the path at 1/6
        let end = heat.at(100.0);
        assert!((end[3] - 1.0 / 6.0).abs() < 1e-9 && (end[7] - 0.25).abs() < 1e-9);
        assert_eq!(heat.hot(0.0, 0.75), vec![0]);
        // one step of the heat equation agrees: dF/dt = -L F at t = 0
        let dt = 1e-6;
        let f = heat.at(dt);
        assert!(
            ((f[1] - f0[1]) / dt - 1.0).abs() < 1e-4,
            "{}",
            (f[1] - f0[1]) / dt
        );
    }

    #[test]
    fn erosion_releases_the_outside_first_and_rupture_is_relative_to_weight() {
        let e = Erosion::new(&[0.0, 2.0, 1.0], 1.0, 0.5);
        assert_eq!(e.due(1.0, |_| false), vec![0]);
        assert_eq!(e.due(1.5, |_| false), vec![0, 2]);
        assert_eq!(e.due(2.0, |i| i == 0), vec![1, 2]);
        assert_eq!(e.release_time(1), 2.0);
        assert!(ruptured(30.0, 1.0, 9.81, 3.0));
        assert!(!ruptured(20.0, 1.0, 9.81, 3.0));
    }
}
