//! Exact integers from `f64` inputs: one common power-of-two scale for a set of inputs.

use glam::DVec3;
use num_bigint::BigInt;
use num_traits::Zero;

/// The inputs of one exact computation, scaled to integers by one common power of two (the
/// smallest exponent among them): every input is `k * 2^scale` with `k` an integer, and a
/// polynomial's sign (or a quotient of two) is that of the integers'. Used by the exact
/// side tests of the clippers and by `delaunay3`'s exact constructions.
#[derive(Copy, Clone, Debug)]
pub struct IntScale {
    /// Every input is `k * 2^scale` with `k` an integer.
    pub scale: i32,
}

impl IntScale {
    /// The scale of all coordinates of `points`.
    pub fn new(points: impl IntoIterator<Item = DVec3>) -> IntScale {
        let mut e = i32::MAX;
        for p in points {
            for c in 0..3 {
                if p[c] != 0.0 {
                    let (_, ex, _) = num_traits::float::FloatCore::integer_decode(p[c]);
                    e = e.min(ex as i32);
                }
            }
        }
        IntScale {
            scale: if e == i32::MAX { 0 } else { e },
        }
    }

    /// `x / 2^scale`, exactly (`x` one of the inputs, or a multiple of `2^scale`).
    pub fn int(&self, x: f64) -> BigInt {
        if x == 0.0 {
            return BigInt::zero();
        }
        let (m, e, s) = num_traits::float::FloatCore::integer_decode(x);
        let v = BigInt::from(m) << ((e as i32 - self.scale) as usize);
        if s < 0 {
            -v
        } else {
            v
        }
    }

    /// The three coordinates of `p` (inputs), exactly.
    pub fn vec3(&self, p: DVec3) -> [BigInt; 3] {
        [self.int(p.x), self.int(p.y), self.int(p.z)]
    }
}
