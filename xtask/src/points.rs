//! Deterministic benchmark point sets and their on-disk formats.
//!
//! Every set is generated here, in Rust, from a fixed seed, so the same invocation always
//! produces bit-identical files for every tool. The lattice sets are scaled into the unit cube by
//! a power of two, so every coordinate is exactly representable and the input stays *exactly*
//! degenerate (co-spherical groups of 8 points), which is the point of those sets.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

pub use regularity::rng::SplitMix64;

/// Fisher-Yates shuffle with a fixed seed.
pub fn shuffle<T>(v: &mut [T], seed: u64) {
    let mut rng = SplitMix64::new(seed);
    for i in (1..v.len()).rev() {
        let j = rng.below(i + 1);
        v.swap(i, j);
    }
}

/// `n` uniform random points in the unit cube [0, 1)^3.
pub fn uniform(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = SplitMix64::new(seed);
    (0..n).map(|_| [rng.f64(), rng.f64(), rng.f64()]).collect()
}

/// Smallest power of two >= `max` (as f64), the exact scale that maps lattice units into [0, 1].
fn pow2_scale(max: u64) -> f64 {
    max.max(1).next_power_of_two() as f64
}

/// The cubic grid `m^3` (i, j, k in 0..m), scaled exactly into the unit cube, in random order.
pub fn grid(m: usize, seed: u64) -> Vec<[f64; 3]> {
    let s = pow2_scale(m as u64 - 1);
    let mut pts = Vec::with_capacity(m * m * m);
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                pts.push([i as f64 / s, j as f64 / s, k as f64 / s]);
            }
        }
    }
    shuffle(&mut pts, seed);
    pts
}

/// The body-centred cubic lattice `2 x m^3`: the grid (i, j, k), i, j, k in 0..m, plus the cell
/// centres (i + 1/2, j + 1/2, k + 1/2), scaled exactly into the unit cube, in random order.
pub fn bcc(m: usize, seed: u64) -> Vec<[f64; 3]> {
    // In half units the corners are 2i and the centres 2i + 1, the largest being 2(m - 1) + 1.
    let s = pow2_scale(2 * m as u64 - 1);
    let mut pts = Vec::with_capacity(2 * m * m * m);
    for off in [0u64, 1] {
        for i in 0..m as u64 {
            for j in 0..m as u64 {
                for k in 0..m as u64 {
                    let c = |t: u64| (2 * t + off) as f64 / s;
                    pts.push([c(i), c(j), c(k)]);
                }
            }
        }
    }
    shuffle(&mut pts, seed);
    pts
}

/// Writes `x y z` per line; Rust's `{}` for f64 is the shortest string that round-trips exactly.
pub fn write_xyz(path: &Path, pts: &[[f64; 3]]) -> io::Result<()> {
    let mut w = BufWriter::with_capacity(1 << 20, File::create(path)?);
    for p in pts {
        writeln!(w, "{} {} {}", p[0], p[1], p[2])?;
    }
    w.flush()
}

/// Writes the CGAL peer's binary format: u64 N, then N * 3 f64, all little-endian.
pub fn write_bin(path: &Path, pts: &[[f64; 3]]) -> io::Result<()> {
    let mut w = BufWriter::with_capacity(1 << 20, File::create(path)?);
    w.write_all(&(pts.len() as u64).to_le_bytes())?;
    for p in pts {
        for c in p {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    fn distinct(pts: &[[f64; 3]]) -> usize {
        pts.iter()
            .map(|p| p.map(f64::to_bits))
            .collect::<HashSet<_>>()
            .len()
    }

    fn in_unit_cube(pts: &[[f64; 3]]) -> bool {
        pts.iter().flatten().all(|&c| (0.0..=1.0).contains(&c))
    }

    #[test]
    fn uniform_is_deterministic_and_in_the_cube() {
        let a = uniform(1000, 7);
        assert_eq!(a, uniform(1000, 7));
        assert_ne!(a, uniform(1000, 8));
        assert!(in_unit_cube(&a));
        assert_eq!(distinct(&a), 1000);
    }

    #[test]
    fn lattices_have_the_right_sizes_and_are_exact() {
        let g = grid(63, 1);
        assert_eq!(g.len(), 250_047);
        assert_eq!(distinct(&g), g.len());
        assert!(in_unit_cube(&g));
        // exactly on the lattice: every coordinate times 64 is an integer in 0..63
        assert!(g
            .iter()
            .flatten()
            .all(|&c| (c * 64.0).fract() == 0.0 && c * 64.0 <= 62.0));
        let b = bcc(50, 1);
        assert_eq!(b.len(), 250_000);
        assert_eq!(distinct(&b), b.len());
        assert!(in_unit_cube(&b));
        assert!(b.iter().flatten().all(|&c| (c * 128.0).fract() == 0.0));
        // a corner and a centre are both present
        assert!(b.contains(&[0.0, 0.0, 0.0]));
        assert!(b.contains(&[1.0 / 128.0, 1.0 / 128.0, 1.0 / 128.0]));
        // quick sizes
        assert_eq!(grid(32, 1).len(), 32_768);
        assert_eq!(bcc(25, 1).len(), 31_250);
    }

    #[test]
    fn lattices_are_shuffled() {
        let g = grid(10, 3);
        let mut sorted = g.clone();
        sorted.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_ne!(g, sorted);
        assert_eq!(g, grid(10, 3));
    }

    #[test]
    fn files_round_trip() {
        let dir = std::env::temp_dir().join(format!("xtask-points-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pts = uniform(500, 11);
        let (xyz, bin) = (dir.join("p.xyz"), dir.join("p.bin"));
        write_xyz(&xyz, &pts).unwrap();
        write_bin(&bin, &pts).unwrap();

        let text = std::fs::read_to_string(&xyz).unwrap();
        let parsed: Vec<[f64; 3]> = text
            .lines()
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
                [v[0], v[1], v[2]]
            })
            .collect();
        assert_eq!(parsed, pts);

        let raw = std::fs::read(&bin).unwrap();
        assert_eq!(raw.len(), 8 + 500 * 24);
        assert_eq!(u64::from_le_bytes(raw[..8].try_into().unwrap()), 500);
        let c1 = f64::from_le_bytes(raw[8 + 8..8 + 16].try_into().unwrap());
        assert_eq!(c1, pts[0][1]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
