//! The workspace's one colour map ([`colormap`]) and the map from G to colour ([`ColorScale`]),
//! used by every figure (moved here from `regularity::criteria`: colours are rendering; the
//! fixed range of G they run over stays there, [`Dim::g_range`]).

use regularity::criteria::Dim;

/// The workspace's one colour map, blue (regular, `t = 0`) through cyan, green and yellow to
/// red (far from regular, `t = 1`), as in the thesis's colour-coded figures (3.6, 3.8, 4.4).
/// `t` is clamped to `[0, 1]`; NaN gives grey.
pub fn colormap(t: f64) -> [u8; 3] {
    if t.is_nan() {
        return [128, 128, 128];
    }
    // stops: blue, cyan, green, yellow, red
    const STOPS: [[f64; 3]; 5] = [
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
    ];
    let x = t.clamp(0.0, 1.0) * 4.0;
    let k = (x as usize).min(3);
    let f = x - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    [0, 1, 2].map(|i| ((a[i] + (b[i] - a[i]) * f) * 255.0).round() as u8)
}

/// The map from G to colour: `G <= lo` is blue, `G >= hi` red ([`colormap`] in between).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ColorScale {
    /// G drawn pure blue.
    pub lo: f64,
    /// G drawn pure red.
    pub hi: f64,
}

impl ColorScale {
    /// The fixed scale of dimension `dim`, [`Dim::g_range`] (where
    /// `regularity::criteria::Histogram::fixed` starts): `[0.0765, 0.0885]` in 3D,
    /// `[0.0795, 0.0915]` in 2D (`G_m` lies 1.9e-3 / 0.7e-3 above the lower end).
    pub fn for_dim(dim: Dim) -> ColorScale {
        let (lo, hi) = dim.g_range();
        ColorScale { lo, hi }
    }

    /// The colour of `g`.
    pub fn color(&self, g: f64) -> [u8; 3] {
        colormap((g - self.lo) / (self.hi - self.lo))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_run_blue_to_red() {
        assert_eq!(colormap(0.0), [0, 0, 255]);
        assert_eq!(colormap(1.0), [255, 0, 0]);
        assert_eq!(colormap(0.5), [0, 255, 0]);
        assert_eq!(colormap(-3.0), colormap(0.0));
        assert_eq!(colormap(f64::NAN), [128, 128, 128]);
        let s = ColorScale::for_dim(Dim::Three);
        // redness grows with G
        let mut last = i32::MIN;
        for k in 0..=20 {
            let [r, _, b] = s.color(s.lo + (s.hi - s.lo) * k as f64 / 20.0);
            let red = r as i32 - b as i32;
            assert!(red >= last, "{k}");
            last = red;
        }
    }
}
