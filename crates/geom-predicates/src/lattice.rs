//! Exact predicates for *lattice* input: points whose coordinates are all integer multiples of a
//! common power of two `2^-k` with small integer numerators. CVT sites on BCC/cubic lattices,
//! grids and voxel data are of this kind, and they are exactly degenerate (co-spherical
//! everywhere): the float filter fails on most queries, and adaptive expansion arithmetic costs
//! about 1.5 us a call. With integer numerators below [`LATTICE_MAX`] the determinants fit in
//! `i128` and are computed exactly in a few nanoseconds.

use crate::Sign;
use glam::DVec3;

/// Largest admissible |numerator| (`2^23`): coordinate differences stay below `2^24`, and every
/// term of the insphere determinant (a lifted entry `<= 3 * 2^48` times three entries `<= 2^24`)
/// summed over the 24 terms stays below `72 * 2^120 < 2^127`.
pub const LATTICE_MAX: i64 = 1 << 23;

/// A common scale `2^k` that turns every coordinate of a point set into an integer of magnitude
/// at most [`LATTICE_MAX`], when one exists.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LatticeScale {
    /// `2^k`.
    pub scale: f64,
    /// Numerators are below `2^bits` in magnitude (`bits <= 23`); with `bits <= 10` the
    /// determinants fit in `i64` (insphere terms below `72 * 2^55 < 2^62`).
    pub bits: i32,
}

impl LatticeScale {
    /// Detects a lattice scale for the coordinates, or `None`.
    pub fn detect(points: &[DVec3]) -> Option<LatticeScale> {
        // lowest set bit and highest exponent over all non-zero coordinates
        let mut lo = i32::MAX;
        let mut hi = i32::MIN;
        for p in points {
            for x in p.to_array() {
                if x == 0.0 {
                    continue;
                }
                if !x.is_finite() {
                    return None;
                }
                let bits = x.to_bits();
                let exp = ((bits >> 52) & 0x7ff) as i32;
                if exp == 0 {
                    return None; // subnormal
                }
                let mant = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
                let e = exp - 1075; // x = mant * 2^e
                lo = lo.min(e + mant.trailing_zeros() as i32);
                hi = hi.max(e + 53);
            }
        }
        if lo == i32::MAX {
            return Some(LatticeScale {
                scale: 1.0,
                bits: 0,
            });
        }
        // |x| < 2^hi and x is a multiple of 2^lo: numerators below 2^(hi - lo)
        if hi - lo > 23 {
            return None;
        }
        Some(LatticeScale {
            scale: 2f64.powi(-lo),
            bits: hi - lo,
        })
    }

    /// The integer numerators of a point (exact: multiplication by a power of two).
    #[inline(always)]
    pub fn int(&self, p: DVec3) -> [i64; 3] {
        [
            (p.x * self.scale) as i64,
            (p.y * self.scale) as i64,
            (p.z * self.scale) as i64,
        ]
    }
}

impl LatticeScale {
    /// Exact orientation of lattice points (`i64` or `i128` by size).
    #[inline]
    pub fn orient3d(&self, a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Sign {
        let (a, b, c, d) = (self.int(a), self.int(b), self.int(c), self.int(d));
        if self.bits <= 10 {
            orient3d_i64(a, b, c, d)
        } else {
            orient3d_int(a, b, c, d)
        }
    }

    /// Exact in-sphere sign of lattice points (`i64` or `i128` by size).
    #[inline]
    pub fn insphere(&self, p: [DVec3; 5]) -> Sign {
        let q = p.map(|x| self.int(x));
        if self.bits <= 10 {
            insphere_i64(q[0], q[1], q[2], q[3], q[4])
        } else {
            insphere_int(q[0], q[1], q[2], q[3], q[4])
        }
    }

    /// [`crate::insphere_sos`] for lattice points (same perturbation, exact integer stages).
    #[inline]
    pub fn insphere_sos(&self, p: [DVec3; 5], idx: [u32; 5]) -> Sign {
        match self.insphere(p) {
            Sign::Zero => self.insphere_perturbed(p, idx),
            s => s,
        }
    }

    /// The perturbation stage of [`LatticeScale::insphere_sos`] alone (the exact sign is known
    /// to be zero).
    #[inline]
    pub fn insphere_perturbed(&self, p: [DVec3; 5], idx: [u32; 5]) -> Sign {
        let q = p.map(|x| self.int(x));
        if self.bits <= 10 {
            crate::sos::lifted_sos5(idx, |i| {
                let r = crate::sos::others(&q, i);
                orient3d_i64(r[0], r[1], r[2], r[3])
            })
        } else {
            crate::sos::lifted_sos5(idx, |i| {
                let r = crate::sos::others(&q, i);
                orient3d_int(r[0], r[1], r[2], r[3])
            })
        }
    }
}

#[inline(always)]
fn sub64(a: [i64; 3], b: [i64; 3]) -> [i64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// [`orient3d_int`] in `i64`, for numerators below `2^10`.
#[inline]
fn orient3d_i64(a: [i64; 3], b: [i64; 3], c: [i64; 3], d: [i64; 3]) -> Sign {
    let (p, q, r) = (sub64(b, a), sub64(c, a), sub64(d, a));
    let det = p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0])
        + p[2] * (q[0] * r[1] - q[1] * r[0]);
    Sign::of_i128(det as i128)
}

/// [`insphere_int`] in `i64`, for numerators below `2^10`.
#[inline]
fn insphere_i64(a: [i64; 3], b: [i64; 3], c: [i64; 3], d: [i64; 3], e: [i64; 3]) -> Sign {
    let r = [sub64(a, e), sub64(b, e), sub64(c, e), sub64(d, e)];
    let l = |v: &[i64; 3]| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let lift = [l(&r[0]), l(&r[1]), l(&r[2]), l(&r[3])];
    let m3 = |x: &[i64; 3], y: &[i64; 3], z: &[i64; 3]| {
        x[0] * (y[1] * z[2] - y[2] * z[1]) - x[1] * (y[0] * z[2] - y[2] * z[0])
            + x[2] * (y[0] * z[1] - y[1] * z[0])
    };
    let det4 = -lift[0] * m3(&r[1], &r[2], &r[3]) + lift[1] * m3(&r[0], &r[2], &r[3])
        - lift[2] * m3(&r[0], &r[1], &r[3])
        + lift[3] * m3(&r[0], &r[1], &r[2]);
    Sign::of_i128(det4 as i128).reversed()
}

#[inline(always)]
fn sub(a: [i64; 3], b: [i64; 3]) -> [i128; 3] {
    [
        (a[0] - b[0]) as i128,
        (a[1] - b[1]) as i128,
        (a[2] - b[2]) as i128,
    ]
}

/// Exact [`crate::orient3d`] for integer points with |coordinates| <= [`LATTICE_MAX`].
#[inline]
pub fn orient3d_int(a: [i64; 3], b: [i64; 3], c: [i64; 3], d: [i64; 3]) -> Sign {
    let (p, q, r) = (sub(b, a), sub(c, a), sub(d, a));
    let det = p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0])
        + p[2] * (q[0] * r[1] - q[1] * r[0]);
    Sign::of_i128(det)
}

/// Exact [`crate::insphere`] for integer points with |coordinates| <= [`LATTICE_MAX`].
#[inline]
pub fn insphere_int(a: [i64; 3], b: [i64; 3], c: [i64; 3], d: [i64; 3], e: [i64; 3]) -> Sign {
    let rows = [sub(a, e), sub(b, e), sub(c, e), sub(d, e)];
    let l = |r: &[i128; 3]| r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    let m = [
        [rows[0][0], rows[0][1], rows[0][2], l(&rows[0])],
        [rows[1][0], rows[1][1], rows[1][2], l(&rows[1])],
        [rows[2][0], rows[2][1], rows[2][2], l(&rows[2])],
        [rows[3][0], rows[3][1], rows[3][2], l(&rows[3])],
    ];
    // Laplace expansion along the lifted column: det4 = sum_i (-1)^(i+3) m[i][3] * minor_i
    let minor = |skip: usize| -> i128 {
        let mut r = [[0i128; 3]; 3];
        let mut k = 0;
        for (i, row) in m.iter().enumerate() {
            if i != skip {
                r[k] = [row[0], row[1], row[2]];
                k += 1;
            }
        }
        r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
            - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0])
    };
    let det4 = -m[0][3] * minor(0) + m[1][3] * minor(1) - m[2][3] * minor(2) + m[3][3] * minor(3);
    // insphere (ours) = -sign det5 = -sign det4 (e translated to the origin)
    Sign::of_i128(det4).reversed()
}

impl Sign {
    /// The sign of an integer.
    #[inline(always)]
    pub fn of_i128(x: i128) -> Sign {
        match x.cmp(&0) {
            std::cmp::Ordering::Greater => Sign::Positive,
            std::cmp::Ordering::Less => Sign::Negative,
            std::cmp::Ordering::Equal => Sign::Zero,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{insphere, orient3d};

    #[test]
    fn matches_exact_predicates_on_lattices() {
        let mut s = 12345u64;
        let mut r = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let sc = 1.0 / 64.0;
        for _ in 0..20000 {
            let mut p = [DVec3::ZERO; 5];
            for q in p.iter_mut() {
                *q = DVec3::new(
                    (r() % 9) as f64 - 4.0,
                    (r() % 9) as f64 - 4.0,
                    (r() % 9) as f64 - 4.0,
                ) * sc;
            }
            let ls = LatticeScale::detect(&p).unwrap();
            let i = p.map(|q| ls.int(q));
            assert_eq!(
                orient3d_int(i[0], i[1], i[2], i[3]),
                orient3d(p[0], p[1], p[2], p[3])
            );
            assert_eq!(
                insphere_int(i[0], i[1], i[2], i[3], i[4]),
                insphere(p[0], p[1], p[2], p[3], p[4])
            );
        }
        // extreme numerators
        let m = LATTICE_MAX as f64;
        let p = [
            DVec3::new(-m, -m, -m),
            DVec3::new(m, -m, -m),
            DVec3::new(-m, m, -m),
            DVec3::new(-m, -m, m),
            DVec3::new(m, m, m),
        ];
        let ls = LatticeScale::detect(&p).unwrap();
        let i = p.map(|q| ls.int(q));
        assert_eq!(
            insphere_int(i[0], i[1], i[2], i[3], i[4]),
            insphere(p[0], p[1], p[2], p[3], p[4])
        );
    }

    #[test]
    fn detection() {
        assert!(LatticeScale::detect(&[DVec3::new(0.1, 0.0, 0.0)]).is_none());
        assert_eq!(
            LatticeScale::detect(&[DVec3::new(0.5, 0.25, 3.0)])
                .unwrap()
                .scale,
            4.0
        );
        assert!(LatticeScale::detect(&[DVec3::new(1e-3, 1.0, 0.0)]).is_none());
        assert!(LatticeScale::detect(&[DVec3::new(2f64.powi(30), 1.0, 0.0)]).is_none());
    }
}
