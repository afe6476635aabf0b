//! Animation samplers at a time (glTF 2.0 3.11 and its Appendix C): `LINEAR` (lerp, slerp for
//! rotations), `STEP`, `CUBICSPLINE` (cubic Hermite with the tangents scaled by the key
//! interval, rotations normalized after); before the first key and after the last the end
//! value is held.

use glam::{DQuat, DVec3};
pub use mesh_io::gltf_skin::Interpolation;

/// Where `t` falls among the key times.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Span {
    /// At (or held at) key `k`.
    Key(usize),
    /// Between keys `k` and `k + 1`, at the fraction `u` of the interval `dt`.
    Between { k: usize, u: f64, dt: f64 },
}

/// Where `t` falls among the non-decreasing, non-empty `times` (hold outside the range; of
/// equal times, the last).
fn locate(times: &[f64], t: f64) -> Span {
    let n = times.len();
    if n <= 1 || t.is_nan() || t <= times[0] {
        return Span::Key(0);
    }
    if t >= times[n - 1] {
        return Span::Key(n - 1);
    }
    // times[k] <= t < times[k + 1]
    let k = times.partition_point(|&x| x <= t) - 1;
    let dt = times[k + 1] - times[k];
    Span::Between {
        k,
        u: (t - times[k]) / dt,
        dt,
    }
}

/// Values that the samplers interpolate (vectors and quaternions as 4-vectors).
trait Value: Copy {
    fn lerp_to(self, other: Self, u: f64) -> Self;
    fn add(self, other: Self) -> Self;
    fn scale(self, s: f64) -> Self;
}

impl Value for DVec3 {
    fn lerp_to(self, other: Self, u: f64) -> Self {
        self + (other - self) * u
    }
    fn add(self, other: Self) -> Self {
        self + other
    }
    fn scale(self, s: f64) -> Self {
        self * s
    }
}

impl Value for DQuat {
    fn lerp_to(self, other: Self, u: f64) -> Self {
        slerp(self, other, u)
    }
    fn add(self, other: Self) -> Self {
        self + other
    }
    fn scale(self, s: f64) -> Self {
        self * s
    }
}

/// The sampled value; `values` holds one value a key, three (in-tangent, value, out-tangent)
/// for [`Interpolation::CubicSpline`]. The caller guarantees the counts (as
/// [`mesh_io::gltf_skin`] checks them); a short `values` gives its last value rather than
/// panicking.
fn sample<V: Value>(interp: Interpolation, times: &[f64], values: &[V], t: f64) -> Option<V> {
    let cubic = interp == Interpolation::CubicSpline;
    let value = |k: usize| {
        let i = if cubic { 3 * k + 1 } else { k };
        values.get(i).or(values.last()).copied()
    };
    match locate(times, t) {
        Span::Key(k) => value(k),
        Span::Between { k, u, dt } => match interp {
            Interpolation::Step => value(k),
            Interpolation::Linear => Some(value(k)?.lerp_to(value(k + 1)?, u)),
            Interpolation::CubicSpline => {
                let out_tangent = values.get(3 * k + 2).copied()?;
                let in_tangent = values.get(3 * (k + 1)).copied()?;
                Some(hermite(
                    [
                        value(k)?,
                        out_tangent.scale(dt),
                        value(k + 1)?,
                        in_tangent.scale(dt),
                    ],
                    u,
                ))
            }
        },
    }
}

/// The cubic Hermite spline `p(u) = (2u³ - 3u² + 1) p0 + (u³ - 2u² + u) m0 + (-2u³ + 3u²) p1 +
/// (u³ - u²) m1` (glTF 2.0 Appendix C) of `[p0, m0, p1, m1]`, tangents already scaled by the
/// interval.
fn hermite<V: Value>([p0, m0, p1, m1]: [V; 4], u: f64) -> V {
    let (u2, u3) = (u * u, u * u * u);
    p0.scale(2.0 * u3 - 3.0 * u2 + 1.0)
        .add(m0.scale(u3 - 2.0 * u2 + u))
        .add(p1.scale(-2.0 * u3 + 3.0 * u2))
        .add(m1.scale(u3 - u2))
}

/// A translation or scale channel at `t` (`None` without values).
pub fn sample_vec3(
    interp: Interpolation,
    times: &[f64],
    values: &[DVec3],
    t: f64,
) -> Option<DVec3> {
    sample(interp, times, values, t)
}

/// A rotation channel at `t`, normalized (`None` without values; a zero quaternion gives the
/// identity).
pub fn sample_rotation(
    interp: Interpolation,
    times: &[f64],
    values: &[DQuat],
    t: f64,
) -> Option<DQuat> {
    sample(interp, times, values, t).map(normalize_or_identity)
}

/// `q / |q|`, the identity for a zero or non-finite `q`.
pub fn normalize_or_identity(q: DQuat) -> DQuat {
    let l = q.length();
    if l > 0.0 && l.is_finite() {
        q / l
    } else {
        DQuat::IDENTITY
    }
}

/// Spherical linear interpolation along the shorter arc (glTF 2.0 Appendix C: `a = acos|q0·q1|`,
/// the sign of the dot product taken into `q1`), normalized; linear where the quaternions
/// nearly coincide.
pub fn slerp(q0: DQuat, q1: DQuat, u: f64) -> DQuat {
    let (q0, q1) = (normalize_or_identity(q0), normalize_or_identity(q1));
    let d = q0.dot(q1);
    let (q1, d) = if d < 0.0 { (-q1, -d) } else { (q1, d) };
    if d > 1.0 - 1e-12 {
        return normalize_or_identity(q0 + (q1 - q0) * u);
    }
    let a = d.min(1.0).acos();
    let s = a.sin();
    normalize_or_identity(q0 * (((1.0 - u) * a).sin() / s) + q1 * ((u * a).sin() / s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_holds_and_finds_the_interval() {
        let t = [0.0, 1.0, 3.0];
        assert_eq!(locate(&t, -1.0), Span::Key(0));
        assert_eq!(locate(&t, 5.0), Span::Key(2));
        assert_eq!(locate(&t, 3.0), Span::Key(2));
        assert_eq!(
            locate(&t, 2.0),
            Span::Between {
                k: 1,
                u: 0.5,
                dt: 2.0
            }
        );
        assert_eq!(
            locate(&t, 1.0),
            Span::Between {
                k: 1,
                u: 0.0,
                dt: 2.0
            }
        );
    }

    #[test]
    fn hermite_ends_and_tangents() {
        let p = [DVec3::X, DVec3::ZERO, DVec3::Y, DVec3::ZERO];
        assert_eq!(hermite(p, 0.0), DVec3::X);
        assert_eq!(hermite(p, 1.0), DVec3::Y);
        assert_eq!(hermite(p, 0.5), DVec3::new(0.5, 0.5, 0.0));
    }
}
