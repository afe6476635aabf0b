//! Initial site positions (thesis 2.4.2 "Initialization", the lattice sampling of 4.1, both
//! compared in 4.2.3).
//!
//! - [`Init::Random`]: uniform random sampling inside the shape ([`Domain::sample`]).
//! - [`Init::Hammersley`]: the Hammersley point set of Quinn et al. 2012 in the shape's
//!   bounding box, keeping the points inside. Thesis 4.2.3: "we construct a bounding box of
//!   the shape, and try different numbers of sites until we exactly obtain [n] sites inside
//!   the shape ... the number of sites inside the shape does not necessarily increase when
//!   more sites are generated in the bounding box". [`initial_sites`] does exactly that search.
//! - [`Init::Lattice`]: the optimal lattice (hexagonal in 2D, body-centred cubic in 3D) "which
//!   includes the input shape", its density "chosen so that there are [n] sites inside the
//!   shape" (thesis 4.1); the spacing is found by bisection.
//!
//! Neither structured initialisation can always give exactly `n` sites (thesis 4.2.3: "it was
//! not possible to create an Hammersley initialization and a BCC lattice with the correct
//! number of sites inside the shapes in these cases"): the closest count found is returned and
//! [`InitResult::n_obtained`] and [`InitResult::detail`] say so. The count is never silently
//! different from the request.

use glam::{DMat3, DVec3};
use tessellation::Lattice3;

use crate::rng::SplitMix;
use crate::{CvtError, Domain};

/// How the initial sites are placed (thesis 2.4.2).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Init {
    /// Uniform random sampling inside the shape, [`Domain::sample`] with the seed.
    Random,
    /// The Hammersley point set (Quinn et al. 2012) of `N` points in the bounding box, those
    /// inside kept, `N` searched so that `n` fall inside (thesis 4.2.3). Point `i` of `N` in
    /// the unit box is `(i / N, phi_2(i))` in 2D and `(i / N, phi_2(i), phi_3(i))` in 3D
    /// (`phi_b` the radical inverse in base `b`), mapped affinely onto the bounding box.
    ///
    /// The seed applies a Cranley–Patterson rotation (every unit coordinate shifted by the
    /// same seeded vector, modulo 1), which keeps the low discrepancy of the set; seed `0`
    /// starts from the plain, unrotated Hammersley set. The count inside is not monotone in
    /// `N` and can step over `n` (by 2 in the ball, for instance); when no `N` near `N0` gives
    /// `n`, further rotations from the seed's stream are searched, up to
    /// [`HAMMERSLEY_ROTATIONS`] and [`HAMMERSLEY_MAX_TRIES`] counts in all. Deterministic for
    /// a seed.
    Hammersley,
    /// The optimal lattice (thesis 3.3, 4.1): hexagonal in 2D (rows along `x`, the planar
    /// layer of [`Lattice3::HexagonalPrism`]), body-centred cubic in 3D ([`Lattice3::Bcc`],
    /// cube axes along `x, y, z`), at nearest-neighbour spacing `s`, scaled about the centre
    /// of the bounding box and shifted by a seeded random vector within one lattice cell, the
    /// points inside kept.
    ///
    /// `s` is found by bisection so that `n` fall inside, from the volume estimate
    /// `s0 = (V / (n v))^(1/m)` (`v` the volume per point at spacing 1), bracketing by factors
    /// of `1.25` then halving the bracket up to [`LATTICE_BISECTIONS`] times. A configuration
    /// is kept only when the spacings `s (1 -+ 1e-9)` give the same count, so that no site
    /// lies within rounding of the boundary; a count reached only there is a jump of the
    /// count over `n`, as when a whole row of the lattice crosses a straight side at once.
    /// Then up to [`LATTICE_OFFSETS`] shifts from the seed's stream are tried, and the
    /// closest count found is returned. Some counts are unreachable by any spacing and shift:
    /// in the unit cube the BCC lattice holds `a1 a2 a3 + b1 b2 b3` points, `a_i, b_i` in
    /// `{q, q + 1}`, so 1000 sites give 1024. Deterministic for a seed.
    Lattice,
}

/// Initial sites and how they were obtained.
#[derive(Clone, Debug, PartialEq)]
pub struct InitResult {
    /// The sites, flat, `m` coordinates each, all inside the shape ([`Domain::contains`]).
    pub sites: Vec<f64>,
    /// The number of sites asked for.
    pub n_requested: usize,
    /// The number of sites returned (`sites.len() / m`); differs from
    /// [`n_requested`](Self::n_requested) when no configuration with exactly that count was
    /// found (the closest one is returned; [`detail`](Self::detail) says so).
    pub n_obtained: usize,
    /// Configurations counted: numbers `N` of box points for [`Init::Hammersley`], (shift,
    /// spacing) pairs for [`Init::Lattice`], 1 for [`Init::Random`].
    pub tried: usize,
    /// A sentence on the result: the method, its parameter, whether the count is exact (the
    /// word "closest" appears exactly when it is not).
    pub detail: String,
    /// [`Init::Lattice`]: the nearest-neighbour spacing `s` of the returned lattice.
    pub spacing: Option<f64>,
    /// [`Init::Hammersley`]: the number `N` of points generated in the bounding box.
    pub box_points: Option<usize>,
}

/// [`Init::Hammersley`]: at most this many box sizes `N` are counted in all, each rotation
/// searching outward from `N0 = n * box volume / shape volume` (`N0, N0 + 1, N0 - 1, N0 + 2,
/// ...`, `N >= n`).
pub const HAMMERSLEY_MAX_TRIES: usize = 1000;

/// [`Init::Hammersley`]: at most this many rotations of the set are searched.
pub const HAMMERSLEY_ROTATIONS: usize = 16;

/// [`Init::Hammersley`]: one rotation's outward search stops upward once a count is this much
/// above `n`, and downward once it is this much below (the count is not monotone in `N`, but
/// its fluctuations are a few points: farther sizes are not worth counting).
pub const HAMMERSLEY_MARGIN: usize = 8;

/// [`Init::Lattice`]: at most this many seeded shifts are tried.
pub const LATTICE_OFFSETS: usize = 16;

/// [`Init::Lattice`]: bisection steps on the spacing per shift (after the bracket is found).
pub const LATTICE_BISECTIONS: usize = 100;

/// Candidate lattice points enumerated per count at most, as a multiple of the candidates at
/// the spacing of the volume estimate (plus `10^4`, and at most [`LATTICE_MAX_CANDIDATES`]):
/// the bracket search for a shape with far fewer points inside than its volume says stops
/// there.
const LATTICE_CANDIDATE_FACTOR: f64 = 64.0;

/// Candidate lattice points enumerated per count at most.
const LATTICE_MAX_CANDIDATES: f64 = 1e8;

/// What the initialisations need of the domain, validated.
struct Shape {
    m: usize,
    lo: DVec3,
    hi: DVec3,
    volume: f64,
    box_volume: f64,
}

fn shape(domain: &dyn Domain, n: usize) -> Result<Shape, CvtError> {
    if n == 0 {
        return Err(CvtError::BadParameter {
            name: "n",
            problem: "zero sites requested".into(),
        });
    }
    let m = domain.dim().m() as usize;
    let volume = domain.volume().abs();
    if !(volume.is_finite() && volume > 0.0) {
        return Err(CvtError::BadParameter {
            name: "domain",
            problem: format!("volume {volume} is not finite and positive"),
        });
    }
    let (lo, hi) = domain.bbox();
    let size = hi - lo;
    let mut box_volume = 1.0;
    for k in 0..m {
        if !(lo[k].is_finite() && hi[k].is_finite() && size[k] > 0.0) {
            return Err(CvtError::BadParameter {
                name: "domain",
                problem: format!("bounding box {lo} .. {hi} is empty or not finite"),
            });
        }
        box_volume *= size[k];
    }
    Ok(Shape {
        m,
        lo,
        hi,
        volume,
        box_volume,
    })
}

/// Initial sites for `n` sites in `domain` by `init` (thesis 2.4.2, 4.1, 4.2.3); see [`Init`]
/// for each method and the role of `seed`.
///
/// Errors: `n == 0`, a domain of zero or non-finite volume or bounding box
/// ([`CvtError::BadParameter`]). A count different from `n` is not an error: see
/// [`InitResult::n_obtained`].
pub fn initial_sites(
    domain: &dyn Domain,
    n: usize,
    init: Init,
    seed: u64,
) -> Result<InitResult, CvtError> {
    let sh = shape(domain, n)?;
    Ok(match init {
        Init::Random => random(domain, &sh, n, seed),
        Init::Hammersley => hammersley(domain, &sh, n, seed),
        Init::Lattice => lattice(domain, &sh, n, seed),
    })
}

fn random(domain: &dyn Domain, sh: &Shape, n: usize, seed: u64) -> InitResult {
    let sites = domain.sample(n, seed);
    let got = sites.len() / sh.m;
    let detail = if got == n {
        format!("uniform random sampling, seed {seed}: {n} sites")
    } else {
        format!(
            "uniform random sampling, seed {seed}: the sampler gave up, closest count {got} of \
             {n}"
        )
    };
    InitResult {
        sites,
        n_requested: n,
        n_obtained: got,
        tried: 1,
        detail,
        spacing: None,
        box_points: None,
    }
}

/// The radical inverse `phi_b(i)`: the base-`b` digits of `i` mirrored about the radix point.
fn radical_inverse(mut i: u64, base: u64) -> f64 {
    let inv = 1.0 / base as f64;
    let mut f = inv;
    let mut r = 0.0;
    while i > 0 {
        r += (i % base) as f64 * f;
        i /= base;
        f *= inv;
    }
    r
}

/// `(u + s) mod 1` for `u, s` in `[0, 1)`.
fn rotate(u: f64, s: f64) -> f64 {
    let v = u + s;
    if v >= 1.0 {
        v - 1.0
    } else {
        v
    }
}

/// Point `i` of the `big_n`-point Hammersley set, rotated by `shift`, in the bounding box.
fn hammersley_point(sh: &Shape, i: usize, big_n: usize, shift: DVec3) -> DVec3 {
    let u = DVec3::new(
        rotate(i as f64 / big_n as f64, shift.x),
        rotate(radical_inverse(i as u64, 2), shift.y),
        if sh.m == 3 {
            rotate(radical_inverse(i as u64, 3), shift.z)
        } else {
            0.0
        },
    );
    sh.lo + (sh.hi - sh.lo) * u
}

/// The points of the `big_n`-point set inside the shape (appended to `out` when given).
fn hammersley_inside(
    domain: &dyn Domain,
    sh: &Shape,
    big_n: usize,
    shift: DVec3,
    mut out: Option<&mut Vec<f64>>,
) -> usize {
    let mut count = 0;
    for i in 0..big_n {
        let p = hammersley_point(sh, i, big_n, shift).to_array();
        if domain.contains(&p[..sh.m]) {
            count += 1;
            if let Some(o) = out.as_deref_mut() {
                o.extend_from_slice(&p[..sh.m]);
            }
        }
    }
    count
}

/// The Cranley–Patterson shift of rotation `attempt` for `seed` (none for the first rotation
/// of seed 0: the plain Hammersley set).
fn hammersley_shift(seed: u64, attempt: usize) -> DVec3 {
    if seed == 0 && attempt == 0 {
        DVec3::ZERO
    } else {
        let mut r = SplitMix::new(seed, attempt as u64);
        DVec3::new(r.unit(), r.unit(), r.unit())
    }
}

fn hammersley(domain: &dyn Domain, sh: &Shape, n: usize, seed: u64) -> InitResult {
    let n0 = ((n as f64 * sh.box_volume / sh.volume).round() as usize).max(n);
    let mut tried = 0;
    // (N, count, rotation): the closest count, first found
    let mut best: Option<(usize, usize, usize)> = None;
    'rotations: for attempt in 0..HAMMERSLEY_ROTATIONS {
        let shift = hammersley_shift(seed, attempt);
        // outward from N0: N0, N0 + 1, N0 - 1, N0 + 2, ...; upward stops once the count is
        // HAMMERSLEY_MARGIN above n, downward once it is that much below or N < n (at most N
        // points fall inside)
        let (mut up_done, mut down_done) = (false, false);
        let mut d = 0usize;
        while !(up_done && down_done) {
            let up = if up_done { None } else { n0.checked_add(d) };
            let down = match n0.checked_sub(d) {
                Some(v) if d > 0 && v >= n && !down_done => Some(v),
                _ if d > 0 => {
                    down_done = true;
                    None
                }
                _ => None,
            };
            if up.is_none() {
                up_done = true;
            }
            for big_n in [up, down].into_iter().flatten() {
                if tried >= HAMMERSLEY_MAX_TRIES {
                    break 'rotations;
                }
                tried += 1;
                let c = hammersley_inside(domain, sh, big_n, shift, None);
                if best.is_none_or(|(_, bc, _)| c.abs_diff(n) < bc.abs_diff(n)) {
                    best = Some((big_n, c, attempt));
                }
                if c == n {
                    break 'rotations;
                }
                if big_n >= n0 && c >= n + HAMMERSLEY_MARGIN {
                    up_done = true;
                }
                if big_n <= n0 && c + HAMMERSLEY_MARGIN <= n {
                    down_done = true;
                }
            }
            d += 1;
        }
    }
    let (big_n, _, attempt) = best.unwrap_or((n0, 0, 0));
    let shift = hammersley_shift(seed, attempt);
    let mut sites = Vec::with_capacity(n * sh.m);
    let got = hammersley_inside(domain, sh, big_n, shift, Some(&mut sites));
    let rot = if shift == DVec3::ZERO {
        "unrotated".to_string()
    } else {
        format!("Cranley-Patterson rotation {} of seed {seed}", attempt + 1)
    };
    let detail = if got == n {
        format!(
            "Hammersley set ({rot}) of {big_n} points in the bounding box (N0 = {n0}): exactly \
             {n} inside after {tried} box sizes"
        )
    } else {
        format!(
            "Hammersley set: no box size N gives exactly {n} inside over {tried} tries around \
             N0 = {n0}; closest count {got} ({:+}) with N = {big_n}, {rot}",
            got as i64 - n as i64
        )
    };
    InitResult {
        sites,
        n_requested: n,
        n_obtained: got,
        tried,
        detail,
        spacing: None,
        box_points: Some(big_n),
    }
}

/// The lattice at nearest-neighbour distance 1 as the columns of a matrix: hexagonal in 2D
/// (the planar layer of [`Lattice3::HexagonalPrism`], third column `z` so that the lattice
/// stays in the plane `z = 0`), body-centred cubic in 3D ([`Lattice3::Bcc`]).
fn lattice_basis(m: usize) -> DMat3 {
    if m == 2 {
        let b = Lattice3::HexagonalPrism { height: 1.0 }.basis();
        DMat3::from_cols(b[0], b[1], DVec3::Z)
    } else {
        let b = Lattice3::Bcc.basis();
        DMat3::from_cols(b[0], b[1], b[2])
    }
}

/// The integer coefficients `k` whose lattice points `c + s B (k + u)` can fall in the box
/// (the box's corners mapped to lattice coordinates), or `None` when they are more than
/// `max_candidates` (or not finite).
fn lattice_range(
    sh: &Shape,
    binv: &DMat3,
    s: f64,
    u: DVec3,
    max_candidates: f64,
) -> Option<(glam::IVec3, glam::IVec3)> {
    let c = (sh.lo + sh.hi) * 0.5;
    let (mut kmin, mut kmax) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for corner in 0..8 {
        let q = DVec3::new(
            if corner & 1 == 0 { sh.lo.x } else { sh.hi.x },
            if corner & 2 == 0 { sh.lo.y } else { sh.hi.y },
            if corner & 4 == 0 { sh.lo.z } else { sh.hi.z },
        );
        let t = *binv * ((q - c) / s) - u;
        kmin = kmin.min(t);
        kmax = kmax.max(t);
    }
    let (kmin, kmax) = (kmin.floor(), kmax.ceil());
    let span = (kmax - kmin) + DVec3::ONE;
    let total = span.x * span.y * span.z;
    if total.is_nan() || total > max_candidates {
        return None;
    }
    Some((kmin.as_ivec3(), kmax.as_ivec3()))
}

/// The lattice `c + s B (k + u)`, `k` integer, `c` the box centre: its points inside (appended
/// to `out` when given), or `None` when more than `max_candidates` would be enumerated.
fn lattice_inside(
    domain: &dyn Domain,
    sh: &Shape,
    b: &DMat3,
    binv: &DMat3,
    s: f64,
    u: DVec3,
    max_candidates: f64,
    mut out: Option<&mut Vec<f64>>,
) -> Option<usize> {
    let (k0, k1) = lattice_range(sh, binv, s, u, max_candidates)?;
    let c = (sh.lo + sh.hi) * 0.5;
    let mut count = 0;
    for i in k0.x..=k1.x {
        for j in k0.y..=k1.y {
            for l in k0.z..=k1.z {
                let k = DVec3::new(i as f64, j as f64, l as f64);
                let p = c + *b * (k + u) * s;
                let pa = p.to_array();
                let in_box = (0..sh.m).all(|a| pa[a] >= sh.lo[a] && pa[a] <= sh.hi[a]);
                if in_box && domain.contains(&pa[..sh.m]) {
                    count += 1;
                    if let Some(o) = out.as_deref_mut() {
                        o.extend_from_slice(&pa[..sh.m]);
                    }
                }
            }
        }
    }
    Some(count)
}

/// The outcome of one lattice count, for the bisection.
enum Count {
    /// Exactly `n` inside, and still `n` at the spacings `s (1 -+ ROBUST)`.
    Exact,
    /// `n` inside only on a jump of the count (points within rounding of the boundary).
    Fragile,
    /// More than `n` inside.
    More,
    /// Fewer than `n` inside.
    Fewer,
    /// Too many candidates to enumerate.
    TooMany,
}

/// Relative change of the spacing under which a configuration must keep its count to be
/// returned (so that no returned site lies within rounding of the boundary on a jump).
const ROBUST: f64 = 1e-9;

fn lattice(domain: &dyn Domain, sh: &Shape, n: usize, seed: u64) -> InitResult {
    let b = lattice_basis(sh.m);
    let binv = b.inverse();
    // the volume per lattice point at spacing 1 (in 2D the third column is the unit z)
    let cell = b.determinant().abs();
    let s0 = (sh.volume / (n as f64 * cell)).powf(1.0 / sh.m as f64);
    let max_candidates = match lattice_range(sh, &binv, s0, DVec3::ZERO, LATTICE_MAX_CANDIDATES) {
        Some((k0, k1)) => {
            let span = (k1 - k0 + glam::IVec3::ONE).as_dvec3();
            (LATTICE_CANDIDATE_FACTOR * span.x * span.y * span.z + 1e4).min(LATTICE_MAX_CANDIDATES)
        }
        None => LATTICE_MAX_CANDIDATES,
    };
    let mut tried = 0;
    // (|count - n|, count, s, u, attempt): the closest robust configuration, first found
    let mut best: Option<(usize, usize, f64, DVec3, usize)> = None;
    'offsets: for attempt in 0..LATTICE_OFFSETS {
        let mut r = SplitMix::new(seed, attempt as u64);
        let u = DVec3::new(r.unit(), r.unit(), if sh.m == 3 { r.unit() } else { 0.0 });
        let mut count = |s: f64| -> Count {
            let mut raw = |s: f64| {
                tried += 1;
                lattice_inside(domain, sh, &b, &binv, s, u, max_candidates, None)
            };
            let Some(c) = raw(s) else {
                return Count::TooMany;
            };
            let improves = best.is_none_or(|bb| c.abs_diff(n) < bb.0);
            if improves {
                let c = Some(c);
                if raw(s * (1.0 - ROBUST)) != c || raw(s * (1.0 + ROBUST)) != c {
                    // on a jump: neither kept nor exact; the bracket's side by the count
                    return match c {
                        Some(c) if c == n => Count::Fragile,
                        Some(c) if c > n => Count::More,
                        _ => Count::Fewer,
                    };
                }
            }
            if improves {
                best = Some((c.abs_diff(n), c, s, u, attempt));
            }
            match c.cmp(&n) {
                std::cmp::Ordering::Equal if improves => Count::Exact,
                // n already reached robustly before: cannot happen (the search stops there)
                std::cmp::Ordering::Equal => Count::Fragile,
                std::cmp::Ordering::Greater => Count::More,
                std::cmp::Ordering::Less => Count::Fewer,
            }
        };
        // bracket [lo, hi]: count(lo) > n > count(hi) (smaller spacing, more points)
        let (mut lo, mut hi) = (s0, s0);
        const GROW: f64 = 1.25;
        match count(s0) {
            Count::Exact => break 'offsets,
            Count::Fragile | Count::TooMany => continue 'offsets,
            Count::More => loop {
                hi *= GROW;
                match count(hi) {
                    Count::Exact => break 'offsets,
                    Count::More => lo = hi,
                    Count::Fewer => break,
                    Count::Fragile | Count::TooMany => continue 'offsets,
                }
                if hi > s0 * 1e6 {
                    continue 'offsets;
                }
            },
            Count::Fewer => loop {
                lo /= GROW;
                match count(lo) {
                    Count::Exact => break 'offsets,
                    Count::Fewer => hi = lo,
                    Count::More => break,
                    // too many candidates: no denser lattice can be counted
                    Count::Fragile | Count::TooMany => continue 'offsets,
                }
            },
        }
        for _ in 0..LATTICE_BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            match count(mid) {
                Count::Exact => break 'offsets,
                Count::More => lo = mid,
                Count::Fewer => hi = mid,
                Count::Fragile | Count::TooMany => break,
            }
        }
    }
    let name = if sh.m == 2 {
        "hexagonal lattice"
    } else {
        "body-centred cubic lattice"
    };
    let Some((_, _, s, u, attempt)) = best else {
        return InitResult {
            sites: Vec::new(),
            n_requested: n,
            n_obtained: 0,
            tried,
            detail: format!(
                "{name}: no spacing could be counted (over {max_candidates:e} candidate points); \
                 closest count 0"
            ),
            spacing: None,
            box_points: None,
        };
    };
    let mut sites = Vec::with_capacity(n * sh.m);
    let got = lattice_inside(
        domain,
        sh,
        &b,
        &binv,
        s,
        u,
        max_candidates,
        Some(&mut sites),
    )
    .unwrap_or(0);
    let detail = if got == n {
        format!(
            "{name} of spacing {s:.6e} (shift {} of seed {seed}): exactly {n} inside after \
             {tried} counts",
            attempt + 1
        )
    } else {
        format!(
            "{name}: no spacing gives exactly {n} inside over {LATTICE_OFFSETS} shifts of seed \
             {seed} ({tried} counts); closest count {got} ({:+}) at spacing {s:.6e}, shift {}",
            got as i64 - n as i64,
            attempt + 1
        )
    };
    InitResult {
        sites,
        n_requested: n,
        n_obtained: got,
        tried,
        detail,
        spacing: Some(s),
        box_points: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radical_inverse_digits() {
        // 6 = 110b -> 0.011b = 3/8; 5 = 12 (base 3) -> 0.21 (base 3) = 2/3 + 1/9
        assert_eq!(radical_inverse(6, 2), 3.0 / 8.0);
        assert!((radical_inverse(5, 3) - (2.0 / 3.0 + 1.0 / 9.0)).abs() < 1e-15);
        assert_eq!(radical_inverse(0, 2), 0.0);
    }

    #[test]
    fn lattice_bases_have_unit_spacing() {
        for m in [2, 3] {
            let b = lattice_basis(m);
            let mut d = f64::INFINITY;
            for i in -2i32..=2 {
                for j in -2i32..=2 {
                    for k in -2i32..=2 {
                        if (i, j, k) == (0, 0, 0) || (m == 2 && k != 0) {
                            continue;
                        }
                        let v = b * DVec3::new(i as f64, j as f64, k as f64);
                        d = d.min(v.length());
                    }
                }
            }
            assert!((d - 1.0).abs() < 1e-15, "m = {m}: {d}");
        }
    }
}
