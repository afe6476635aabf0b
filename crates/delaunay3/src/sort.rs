//! Insertion order: Biased Randomized Insertion Order (BRIO, Amenta-Choi-Rote) with each round
//! sorted along a 3D Hilbert curve, as in CGAL's `spatial_sort` and geogram's `compute_BRIO_order`.
//!
//! The points are shuffled, then split into rounds of geometrically growing size (each round is
//! 7/8 of what remains, the first round is at most [`FIRST_ROUND`] points); each round is sorted by
//! its Hilbert key on a 2^10 grid over the bounding box. Consecutive insertions are then close in
//! space, so the walk from the last created tetrahedron is short, while the randomisation between
//! rounds keeps the expected cost optimal.

use glam::DVec3;
use rayon::prelude::*;

/// Rounds smaller than this are not split further.
pub const FIRST_ROUND: usize = 1000;

/// Result of [`brio_order`]: the order and the round boundaries (`rounds[i]..rounds[i+1]`).
#[derive(Clone, Debug, Default)]
pub struct Brio {
    /// Point indices in insertion order.
    pub order: Vec<u32>,
    /// Start offsets of the rounds in `order`, followed by `order.len()`.
    pub rounds: Vec<usize>,
}

/// Small, fast, deterministic generator (xorshift64*), used for shuffles and walk starts.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed (any value).
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform integer in `0..n` (n > 0).
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        (((self.next_u64() >> 32) * n as u64) >> 32) as usize
    }
}

/// Hilbert index of a point of the grid `[0, 2^bits)^3` (Skilling's transpose algorithm).
#[inline]
pub fn hilbert3(mut x: [u32; 3], bits: u32) -> u64 {
    let m = 1u32 << (bits - 1);
    // inverse undo excess work
    // (branch-free: the bit tests are data-dependent coin flips for random points, and the
    // branchy form spent ~200 cycles a key in mispredictions)
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            // all ones iff bit q of x[i] is set
            let set = 0u32.wrapping_sub((x[i] & q != 0) as u32);
            // set: invert the low bits of x[0]; clear: exchange the low bits of x[0] and x[i]
            let t = (x[0] ^ x[i]) & p & !set;
            x[0] ^= (p & set) | t;
            x[i] ^= t;
        }
        q >>= 1;
    }
    // Gray encode
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    let mut q = m;
    while q > 1 {
        t ^= (q - 1) & 0u32.wrapping_sub((x[2] & q != 0) as u32);
        q >>= 1;
    }
    for v in x.iter_mut() {
        *v ^= t;
    }
    // interleave the transposed bits, most significant first
    let mut key = 0u64;
    for b in (0..bits).rev() {
        for v in x.iter() {
            key = (key << 1) | ((v >> b) & 1) as u64;
        }
    }
    key
}

/// Axis-aligned bounding box of the points.
pub fn bbox(points: &[DVec3]) -> (DVec3, DVec3) {
    points
        .par_iter()
        .fold(
            || (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
        .reduce(
            || (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |a, b| (a.0.min(b.0), a.1.max(b.1)),
        )
}

/// Computes the BRIO + Hilbert insertion order of `points`.
pub fn brio_order(points: &[DVec3], seed: u64, parallel: bool) -> Brio {
    let n = points.len();
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut rng = Rng::new(seed ^ 0xB810);
    for i in (1..n).rev() {
        let j = rng.below(i + 1);
        order.swap(i, j);
    }
    // round boundaries, from the end: each round is 7/8 of what precedes it
    let mut bounds = vec![n];
    let mut end = n;
    while end > FIRST_ROUND {
        let start = end / 8;
        bounds.push(start);
        end = start;
    }
    if end > 0 {
        bounds.push(0);
    }
    bounds.reverse();
    if bounds.is_empty() || bounds[0] != 0 {
        bounds.insert(0, 0);
    }
    bounds.dedup();
    let (lo, hi) = bbox(points);
    let ext = (hi - lo).max(DVec3::splat(f64::MIN_POSITIVE));
    // 2^10 cells an axis (1.1e9 cells) order any point set we triangulate well enough for
    // locality; fewer levels make the key cheaper.
    const BITS: u32 = 10;
    let scale = ((1u64 << BITS) - 1) as f64;
    let key = |p: &DVec3| -> u32 {
        let q = (*p - lo) / ext * scale;
        hilbert3(
            [
                q.x.clamp(0.0, scale) as u32,
                q.y.clamp(0.0, scale) as u32,
                q.z.clamp(0.0, scale) as u32,
            ],
            BITS,
        ) as u32
    };
    // The keys are computed in input order (a sequential pass over the points) and then read
    // in shuffled order from this 4-byte-a-point array: computing them in shuffled order would
    // take a cache miss on the 24-byte points every key (measured: 0.2 s of 10^6 points).
    let mut keys: Vec<u32> = Vec::new();
    if parallel {
        points.par_iter().map(key).collect_into_vec(&mut keys);
    } else {
        keys.extend(points.iter().map(key));
    }
    // key (30 bits) and index packed in one u64: one integer compare a sort step
    let mut keyed: Vec<u64> = Vec::new();
    for w in bounds.windows(2) {
        let r = &mut order[w[0]..w[1]];
        keyed.clear();
        let pack = |&i: &u32| ((keys[i as usize] as u64) << 32) | i as u64;
        if parallel {
            r.par_iter().map(pack).collect_into_vec(&mut keyed);
            keyed.par_sort_unstable();
        } else {
            keyed.extend(r.iter().map(pack));
            keyed.sort_unstable();
        }
        for (dst, &k) in r.iter_mut().zip(keyed.iter()) {
            *dst = k as u32;
        }
    }
    Brio {
        order,
        rounds: bounds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hilbert_is_a_bijection_with_unit_steps() {
        let bits = 3;
        let side = 1u32 << bits;
        let mut cells = vec![[0u32; 3]; (side * side * side) as usize];
        for x in 0..side {
            for y in 0..side {
                for z in 0..side {
                    let k = hilbert3([x, y, z], bits) as usize;
                    cells[k] = [x, y, z];
                }
            }
        }
        for w in cells.windows(2) {
            let d: u32 = (0..3).map(|i| w[0][i].abs_diff(w[1][i])).sum();
            assert_eq!(d, 1, "consecutive Hilbert cells must be face neighbours");
        }
    }

    #[test]
    fn brio_is_a_permutation() {
        let pts: Vec<DVec3> = (0..5000)
            .map(|i| DVec3::new((i % 17) as f64, (i % 13) as f64, (i % 7) as f64))
            .collect();
        let b = brio_order(&pts, 1, false);
        let mut o = b.order.clone();
        o.sort_unstable();
        assert!(o.iter().enumerate().all(|(i, &v)| i as u32 == v));
        assert_eq!(*b.rounds.first().unwrap(), 0);
        assert_eq!(*b.rounds.last().unwrap(), 5000);
        assert_eq!(b.order, brio_order(&pts, 1, true).order);
    }
}
