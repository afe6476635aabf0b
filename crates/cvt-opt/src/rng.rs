//! A small seeded generator (SplitMix64) for the initialisations and the Monte-Carlo
//! perturbations: reproducible for a seed, independent of the number of threads.

use regularity::rng::SplitMix64;

/// A stream of `regularity`'s SplitMix64 for a (seed, stream) pair.
#[derive(Clone, Debug)]
pub(crate) struct SplitMix(SplitMix64);

impl SplitMix {
    /// A stream for `seed`, decorrelated from the streams of `(seed, stream)` with another
    /// `stream` (the seed and the stream index are mixed, not added).
    pub(crate) fn new(seed: u64, stream: u64) -> SplitMix {
        let mut s = SplitMix64(seed ^ 0x6A09_E667_F3BC_C909);
        let a = s.next_u64();
        let mut t = SplitMix64(a ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        t.next_u64();
        SplitMix(t)
    }

    /// A uniform `f64` in `[0, 1)` (53 random bits).
    pub(crate) fn unit(&mut self) -> f64 {
        self.0.f64()
    }

    /// A uniform point of the unit ball in `m` dimensions (rejection from the cube
    /// `[-1, 1)^m`; acceptance `pi/4` in 2D, `pi/6` in 3D).
    pub(crate) fn in_ball(&mut self, m: usize) -> [f64; 3] {
        loop {
            let mut v = [0.0; 3];
            for c in v.iter_mut().take(m) {
                *c = 2.0 * self.unit() - 1.0;
            }
            if v.iter().map(|c| c * c).sum::<f64>() < 1.0 {
                return v;
            }
        }
    }
}
