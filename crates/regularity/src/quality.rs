//! Element quality of tetrahedral meshes (VQ1–VQ4, thesis 5.3.4.2) and of boundary triangles
//! (SQ1–SQ4, thesis 5.3.4.3), as Yan et al. (2013) define them; angles in degrees.
//!
//! | metric | tetrahedron | triangle | regular element |
//! |---|---|---|---|
//! | 1 | smallest dihedral angle | smallest angle | 70.53° / 60° |
//! | 2 | largest dihedral angle | largest angle | 70.53° / 60° |
//! | 3 | radius ratio `3 r_i / r_c` | radius ratio `2 r_i / r_c` | 1 |
//! | 4 | `12 cbrt(9 V^2) / Σ l_ij^2` | `4 sqrt(3) S / Σ l_ij^2` | 1 |
//!
//! The ratio metrics are 0 for a flat element and 1 only for the regular one. A flat
//! tetrahedron (four coplanar corners in convex position, a *sliver*) has dihedral angles of 0°
//! and 180°. Angles are taken with `atan2(|u × v|, u · v)`, accurate also near 0° and 180°; an
//! angle at a zero-length edge or a zero-area face is undefined (NaN) and [`Stats`] counts it
//! apart.

use crate::CompensatedSum;
use glam::DVec3;

/// VQ1–VQ4 of one tetrahedron (thesis 5.3.4.2).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TetQuality {
    /// VQ1: the smallest of the six dihedral angles, degrees.
    pub min_dihedral: f64,
    /// VQ2: the largest dihedral angle, degrees.
    pub max_dihedral: f64,
    /// VQ3: `3 r_i / r_c` (inscribed over circumscribed radius, scaled to 1 when regular).
    pub radius_ratio: f64,
    /// VQ4: `12 (9 V^2)^(1/3) / Σ l_ij^2`.
    pub mesh_quality: f64,
}

/// SQ1–SQ4 of one triangle (thesis 5.3.4.3).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TriQuality {
    /// SQ1: the smallest angle, degrees.
    pub min_angle: f64,
    /// SQ2: the largest angle, degrees.
    pub max_angle: f64,
    /// SQ3: `2 r_i / r_c`.
    pub radius_ratio: f64,
    /// SQ4: `4 sqrt(3) S / Σ l_ij^2`.
    pub mesh_quality: f64,
}

/// The angle between `u` and `v` in degrees, NaN if either is zero.
fn angle_deg(u: DVec3, v: DVec3) -> f64 {
    if u == DVec3::ZERO || v == DVec3::ZERO {
        return f64::NAN;
    }
    u.cross(v).length().atan2(u.dot(v)).to_degrees()
}

/// VQ1–VQ4 of the tetrahedron `(a, b, c, d)` (either orientation).
pub fn tet_quality(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> TetQuality {
    let p = [a, b, c, d];
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut undefined = false;
    for (i, j, k, l) in [
        (0, 1, 2, 3),
        (0, 2, 1, 3),
        (0, 3, 1, 2),
        (1, 2, 0, 3),
        (1, 3, 0, 2),
        (2, 3, 0, 1),
    ] {
        // the dihedral angle at edge (i, j): the angle between the normals e x u and e x v of
        // its two faces, both turned the same way about e (the angle between the other
        // corners' directions perpendicular to the edge). Orientation-free, so a flat
        // tetrahedron gets its limits 0 and 180 degrees.
        let e = p[j] - p[i];
        let t = angle_deg(e.cross(p[k] - p[i]), e.cross(p[l] - p[i]));
        if t.is_nan() {
            undefined = true;
        } else {
            lo = lo.min(t);
            hi = hi.max(t);
        }
    }
    if undefined {
        (lo, hi) = (f64::NAN, f64::NAN);
    }
    let u = b - a;
    let v = c - a;
    let w = d - a;
    let det = u.dot(v.cross(w));
    let vol = det.abs() / 6.0;
    let area = (u.cross(v).length()
        + v.cross(w).length()
        + w.cross(u).length()
        + (c - b).cross(d - b).length())
        / 2.0;
    let l2 = u.length_squared()
        + v.length_squared()
        + w.length_squared()
        + (c - b).length_squared()
        + (d - b).length_squared()
        + (d - c).length_squared();
    let radius_ratio = if vol == 0.0 {
        0.0
    } else {
        // circumcentre relative to a
        let o = (v.cross(w) * u.length_squared()
            + w.cross(u) * v.length_squared()
            + u.cross(v) * w.length_squared())
            / (2.0 * det);
        let r_in = 3.0 * vol / area;
        3.0 * r_in / o.length()
    };
    let mesh_quality = if l2 == 0.0 {
        0.0
    } else {
        12.0 * (9.0 * vol * vol).cbrt() / l2
    };
    TetQuality {
        min_dihedral: lo,
        max_dihedral: hi,
        radius_ratio,
        mesh_quality,
    }
}

/// SQ1–SQ4 of the triangle `(a, b, c)`.
pub fn tri_quality(a: DVec3, b: DVec3, c: DVec3) -> TriQuality {
    let angles = [
        angle_deg(b - a, c - a),
        angle_deg(c - b, a - b),
        angle_deg(a - c, b - c),
    ];
    let (lo, hi) = if angles.iter().any(|x| x.is_nan()) {
        (f64::NAN, f64::NAN)
    } else {
        (
            angles.iter().copied().fold(f64::INFINITY, f64::min),
            angles.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let (la, lb, lc) = ((c - b).length(), (a - c).length(), (b - a).length());
    let s = (b - a).cross(c - a).length() / 2.0;
    let l2 = la * la + lb * lb + lc * lc;
    let radius_ratio = if s == 0.0 {
        0.0
    } else {
        // r_i = S / semiperimeter, r_c = la lb lc / (4 S)
        let r_in = 2.0 * s / (la + lb + lc);
        let r_c = la * lb * lc / (4.0 * s);
        2.0 * r_in / r_c
    };
    let mesh_quality = if l2 == 0.0 {
        0.0
    } else {
        4.0 * 3f64.sqrt() * s / l2
    };
    TriQuality {
        min_angle: lo,
        max_angle: hi,
        radius_ratio,
        mesh_quality,
    }
}

/// Mean, minimum and maximum of one metric over a mesh (how thesis Tables 5.2–5.3 report
/// them); undefined (NaN) values are counted apart and left out.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Stats {
    /// Defined values.
    pub count: usize,
    /// Undefined (NaN) values, left out of the others.
    pub undefined: usize,
    /// Mean of the defined values (NaN when there are none).
    pub mean: f64,
    /// Smallest defined value (NaN when there are none).
    pub min: f64,
    /// Largest defined value (NaN when there are none).
    pub max: f64,
}

impl Stats {
    /// The statistics of `values`.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Stats {
        let (mut sum, mut count, mut undefined) = (CompensatedSum::ZERO, 0, 0);
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        for x in values {
            if x.is_nan() {
                undefined += 1;
                continue;
            }
            sum.add(x);
            count += 1;
            min = min.min(x);
            max = max.max(x);
        }
        if count == 0 {
            (min, max) = (f64::NAN, f64::NAN);
        }
        Stats {
            count,
            undefined,
            mean: sum.value() / count as f64,
            min,
            max,
        }
    }
}

/// Statistics of the four metrics of a mesh: `[Q1, Q2, Q3, Q4]`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct QualityStats {
    /// VQ1 / SQ1, VQ2 / SQ2, VQ3 / SQ3, VQ4 / SQ4.
    pub q: [Stats; 4],
}

/// A simplex of a mesh given to [`tet_mesh_quality`] or [`tri_mesh_quality`] references a
/// vertex that does not exist.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IndexError {
    /// `"tetrahedron"` or `"triangle"`.
    pub element: &'static str,
    /// The simplex's index.
    pub index: usize,
    /// The vertex index it references.
    pub vertex: u32,
    /// The number of vertices.
    pub vertices: usize,
}

impl std::fmt::Display for IndexError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {} references vertex {} of {}",
            self.element, self.index, self.vertex, self.vertices
        )
    }
}

impl std::error::Error for IndexError {}

/// VQ1–VQ4 statistics of the tetrahedra `tets` (indices into `points`, checked: an index out
/// of range is an error naming the tetrahedron).
pub fn tet_mesh_quality(points: &[DVec3], tets: &[[u32; 4]]) -> Result<QualityStats, IndexError> {
    let mut q = Vec::with_capacity(tets.len());
    for (k, t) in tets.iter().enumerate() {
        if let Some(&v) = t.iter().find(|&&v| v as usize >= points.len()) {
            return Err(IndexError {
                element: "tetrahedron",
                index: k,
                vertex: v,
                vertices: points.len(),
            });
        }
        let [a, b, c, d] = t.map(|i| points[i as usize]);
        q.push(tet_quality(a, b, c, d));
    }
    Ok(QualityStats {
        q: [
            Stats::of(q.iter().map(|x| x.min_dihedral)),
            Stats::of(q.iter().map(|x| x.max_dihedral)),
            Stats::of(q.iter().map(|x| x.radius_ratio)),
            Stats::of(q.iter().map(|x| x.mesh_quality)),
        ],
    })
}

/// SQ1–SQ4 statistics of the triangles `tris` (indices into `points`, checked).
pub fn tri_mesh_quality(points: &[DVec3], tris: &[[u32; 3]]) -> Result<QualityStats, IndexError> {
    let mut q = Vec::with_capacity(tris.len());
    for (k, t) in tris.iter().enumerate() {
        if let Some(&v) = t.iter().find(|&&v| v as usize >= points.len()) {
            return Err(IndexError {
                element: "triangle",
                index: k,
                vertex: v,
                vertices: points.len(),
            });
        }
        let [a, b, c] = t.map(|i| points[i as usize]);
        q.push(tri_quality(a, b, c));
    }
    Ok(QualityStats {
        q: [
            Stats::of(q.iter().map(|x| x.min_angle)),
            Stats::of(q.iter().map(|x| x.max_angle)),
            Stats::of(q.iter().map(|x| x.radius_ratio)),
            Stats::of(q.iter().map(|x| x.mesh_quality)),
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn regular_tet() -> [DVec3; 4] {
        [
            [1.0, 1.0, 1.0],
            [1.0, -1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-1.0, -1.0, 1.0],
        ]
        .map(DVec3::from_array)
    }

    #[test]
    fn regular_elements_score_one() {
        let [a, b, c, d] = regular_tet();
        let q = tet_quality(a, b, c, d);
        let dihedral = (1.0f64 / 3.0).acos().to_degrees(); // 70.528779...
        assert!((dihedral - 70.53).abs() < 5e-3);
        assert!((q.min_dihedral - dihedral).abs() < 1e-12, "{q:?}");
        assert!((q.max_dihedral - dihedral).abs() < 1e-12);
        assert!((q.radius_ratio - 1.0).abs() < 1e-14);
        assert!((q.mesh_quality - 1.0).abs() < 1e-14);
        // orientation and scale do not matter
        let s = 1e-3;
        let (qs, q1) = (
            tet_quality(b * s, a * s, c * s, d * s),
            tet_quality(b, a, c, d),
        );
        assert!((qs.mesh_quality - q1.mesh_quality).abs() < 1e-15);
        assert!((qs.radius_ratio - q1.radius_ratio).abs() < 1e-15);
        let t = tri_quality(DVec3::ZERO, DVec3::X, DVec3::new(0.5, 0.75f64.sqrt(), 0.0));
        assert!((t.min_angle - 60.0).abs() < 1e-12 && (t.max_angle - 60.0).abs() < 1e-12);
        assert!((t.radius_ratio - 1.0).abs() < 1e-14);
        assert!((t.mesh_quality - 1.0).abs() < 1e-14);
    }

    #[test]
    fn known_shapes() {
        // the corner tet of a cube: dihedral angles 90 (x3), 54.74 (x3, acos(1/sqrt 3))
        let q = tet_quality(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z);
        assert!((q.max_dihedral - 90.0).abs() < 1e-12);
        assert!((q.min_dihedral - (1.0f64 / 3f64.sqrt()).acos().to_degrees()).abs() < 1e-12);
        // r_i = 1/(3+sqrt 3), r_c = sqrt(3)/2
        let rr = 3.0 / (3.0 + 3f64.sqrt()) / (3f64.sqrt() / 2.0);
        assert!((q.radius_ratio - rr).abs() < 1e-14);
        // right isosceles triangle: 45, 90; 2 r_i / r_c = 2 (2 - sqrt 2) / sqrt 2
        let t = tri_quality(DVec3::ZERO, DVec3::X, DVec3::Y);
        assert!((t.min_angle - 45.0).abs() < 1e-12 && (t.max_angle - 90.0).abs() < 1e-12);
        let r_in = 1.0 / (2.0 + 2f64.sqrt());
        assert!((t.radius_ratio - 2.0 * r_in / (2f64.sqrt() / 2.0)).abs() < 1e-14);
        assert!((t.mesh_quality - 4.0 * 3f64.sqrt() * 0.5 / 4.0).abs() < 1e-15);
    }

    #[test]
    fn slivers_score_near_zero() {
        // a square's corners lifted alternately by +-h: a sliver as h -> 0
        for h in [1e-2, 1e-4, 0.0] {
            let q = tet_quality(
                DVec3::new(0.0, 0.0, h),
                DVec3::new(1.0, 0.0, -h),
                DVec3::new(1.0, 1.0, h),
                DVec3::new(0.0, 1.0, -h),
            );
            assert!(q.radius_ratio < 10.0 * h + 1e-300, "{h} {q:?}");
            assert!(
                q.mesh_quality < 3.0 * h.powf(2.0 / 3.0) + 1e-300,
                "{h} {q:?}"
            );
            assert!(q.min_dihedral < 400.0 * h.max(1e-300), "{h} {q:?}");
            assert!(q.max_dihedral > 180.0 - 400.0 * h - 1e-12, "{h} {q:?}");
        }
        // a needle triangle
        let t = tri_quality(DVec3::ZERO, DVec3::X, DVec3::new(0.5, 1e-6, 0.0));
        assert!(t.radius_ratio < 1e-5 && t.mesh_quality < 1e-5 && t.min_angle < 1e-3);
        assert!((t.max_angle - 180.0).abs() < 1e-3);
        // zero-length edge: angles undefined, ratios 0
        let t = tri_quality(DVec3::ZERO, DVec3::ZERO, DVec3::X);
        assert!(t.min_angle.is_nan() && t.radius_ratio == 0.0 && t.mesh_quality == 0.0);
    }

    #[test]
    fn mesh_statistics() {
        let mut pts = regular_tet().to_vec();
        pts.push(DVec3::new(1.0, 1.0, -1.0));
        let st = tet_mesh_quality(&pts, &[[0, 1, 2, 3], [0, 1, 2, 4]]).unwrap();
        assert_eq!(st.q[3].count, 2);
        assert!((st.q[3].max - 1.0).abs() < 1e-14);
        assert!(st.q[3].min < 1.0 && st.q[3].mean < 1.0);
        assert_eq!(
            tet_mesh_quality(&pts, &[[0, 1, 2, 9]])
                .unwrap_err()
                .to_string(),
            "tetrahedron 0 references vertex 9 of 5"
        );
        let st = tri_mesh_quality(&pts, &[[0, 0, 1], [0, 1, 2]]).unwrap();
        assert_eq!((st.q[0].count, st.q[0].undefined), (1, 1));
        assert!((st.q[0].mean - 60.0).abs() < 1e-12);
        assert!(tri_mesh_quality(&pts, &[[7, 1, 2]]).is_err());
    }
}
