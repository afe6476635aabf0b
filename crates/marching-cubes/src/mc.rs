//! The per-cube part of Lewiner's Marching Cubes 33: case classification, the face and
//! interior ambiguity tests and the tiling selection, ported from scikit-image's
//! `_marching_cubes_lewiner_cy.pyx` (itself a port of Lewiner's C++ `MarchingCubes.cpp`).
//!
//! Cube corners (skimage's `v0..v7`), with `(dx, dy, dz)` offsets from the cube's min node:
//! `0 (0,0,0)`, `1 (1,0,0)`, `2 (1,1,0)`, `3 (0,1,0)`, `4 (0,0,1)`, `5 (1,0,1)`, `6 (1,1,1)`,
//! `7 (0,1,1)`. Edges `0..3` are the bottom ring `0-1, 1-2, 2-3, 3-0`, `4..7` the top ring,
//! `8..11` the verticals `0-4, 1-5, 2-6, 3-7`; code `12` is the cube's centre vertex.

use crate::luts::*;

/// `np.spacing(1.0)`: skimage's "FLT_EPSILON" (it is the f64 epsilon).
pub(crate) const EPS: f64 = f64::EPSILON;

/// A lookup table: flattened `i8` values with the row lengths of its 2nd and 3rd axes.
pub struct Lut {
    pub(crate) v: &'static [i8],
    pub(crate) l1: usize,
    pub(crate) l2: usize,
}

impl Lut {
    #[inline(always)]
    fn get1(&self, i: usize) -> i32 {
        self.v[i] as i32
    }
    #[inline(always)]
    fn get2(&self, i: usize, j: usize) -> i32 {
        self.v[i * self.l1 + j] as i32
    }
    #[inline(always)]
    fn row2(&self, i: usize, nt: usize) -> &'static [i8] {
        &self.v[i * self.l1..i * self.l1 + 3 * nt]
    }
    #[inline(always)]
    fn row3(&self, i: usize, j: usize, nt: usize) -> &'static [i8] {
        let o = (i * self.l1 + j) * self.l2;
        &self.v[o..o + 3 * nt]
    }
}

/// The relative `(dx, dy, dz)` of the two ends of each cube edge (skimage's
/// `EDGETORELATIVEPOS{X,Y,Z}`).
pub(crate) const EDGE_REL: [[[u8; 3]; 2]; 12] = [
    [[0, 0, 0], [1, 0, 0]],
    [[1, 0, 0], [1, 1, 0]],
    [[1, 1, 0], [0, 1, 0]],
    [[0, 1, 0], [0, 0, 0]],
    [[0, 0, 1], [1, 0, 1]],
    [[1, 0, 1], [1, 1, 1]],
    [[1, 1, 1], [0, 1, 1]],
    [[0, 1, 1], [0, 0, 1]],
    [[0, 0, 0], [0, 0, 1]],
    [[1, 0, 0], [1, 0, 1]],
    [[1, 1, 0], [1, 1, 1]],
    [[0, 1, 0], [0, 1, 1]],
];

/// Corner offsets of `v0..v7`.
pub(crate) const CORNER: [[u8; 3]; 8] = [
    [0, 0, 0],
    [1, 0, 0],
    [1, 1, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 0, 1],
    [1, 1, 1],
    [0, 1, 1],
];

/// The case index of iso-subtracted corner values: bit `i` set where `v_i > 0`.
#[inline(always)]
pub(crate) fn cube_index(v: &[f64; 8]) -> usize {
    let mut index = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > 0.0 {
            index |= 1 << i;
        }
    }
    index
}

/// Position of the vertex of edge code `vi` (`0..=12`) relative to the cube's min node, in
/// grid units, computed exactly as skimage does (inverse-distance weights
/// `1 / (eps + |v|)`, the same operation order, so the same doubles).
#[inline]
pub(crate) fn edge_point(v: &[f64; 8], vi: usize) -> [f64; 3] {
    if vi == 12 {
        return center_point(v);
    }
    let [a, b] = EDGE_REL[vi];
    let ia = corner_of(a);
    let ib = corner_of(b);
    let w1 = 1.0 / (EPS + v[ia].abs());
    let w2 = 1.0 / (EPS + v[ib].abs());
    let mut out = [0.0; 3];
    let mut ff = 0.0;
    ff += w1;
    ff += w2;
    for k in 0..3 {
        let mut f = 0.0;
        f += a[k] as f64 * w1;
        f += b[k] as f64 * w2;
        out[k] = f / ff;
    }
    out
}

#[inline(always)]
fn corner_of(d: [u8; 3]) -> usize {
    // the skimage numbering is not the bitwise xyz code: 2 <-> 3 and 6 <-> 7 swapped
    const M: [usize; 8] = [0, 1, 3, 2, 4, 5, 7, 6];
    M[(d[2] * 4 + d[1] * 2 + d[0]) as usize]
}

/// skimage's `calculate_center_vertex` (the same weighted mean of the 8 corners).
pub(crate) fn center_point(v: &[f64; 8]) -> [f64; 3] {
    let (mut fx, mut fy, mut fz, mut ff) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for i in 0..8 {
        let w = 1.0 / (EPS + v[i].abs());
        let c = CORNER[i];
        fx += c[0] as f64 * w;
        fy += c[1] as f64 * w;
        fz += c[2] as f64 * w;
        ff += w;
    }
    [fx / ff, fy / ff, fz / ff]
}

/// The face test: whether the face `face` (signed, as in the tables) is "joined".
fn test_face(v: &[f64; 8], face: i32) -> bool {
    let (a, b, c, d) = match face.abs() {
        1 => (v[0], v[4], v[5], v[1]),
        2 => (v[1], v[5], v[6], v[2]),
        3 => (v[2], v[6], v[7], v[3]),
        4 => (v[3], v[7], v[4], v[0]),
        5 => (v[0], v[3], v[2], v[1]),
        6 => (v[4], v[7], v[6], v[5]),
        _ => (0.0, 0.0, 0.0, 0.0),
    };
    let ac_bd = a * c - b * d;
    if ac_bd > -EPS && ac_bd < EPS {
        face >= 0
    } else {
        face as f64 * a * ac_bd >= 0.0
    }
}

/// The interior test (cases 4, 6, 7, 10, 12, 13).
fn test_internal(v: &[f64; 8], case: i32, config: usize, subconfig: usize, s: i32) -> bool {
    let (at, bt, ct, dt);
    if case == 4 || case == 10 {
        let a = (v[4] - v[0]) * (v[6] - v[2]) - (v[7] - v[3]) * (v[5] - v[1]);
        let b = v[2] * (v[4] - v[0]) + v[0] * (v[6] - v[2])
            - v[1] * (v[7] - v[3])
            - v[3] * (v[5] - v[1]);
        let t = -b / (2.0 * a + EPS);
        // (not `!(0..=1).contains(&t)`: a NaN `t` must go on, as in the original)
        #[allow(clippy::manual_range_contains)]
        if t < 0.0 || t > 1.0 {
            return s > 0;
        }
        at = v[0] + (v[4] - v[0]) * t;
        bt = v[3] + (v[7] - v[3]) * t;
        ct = v[2] + (v[6] - v[2]) * t;
        dt = v[1] + (v[5] - v[1]) * t;
    } else {
        let edge = match case {
            6 => TEST6.get2(config, 2),
            7 => TEST7.get2(config, 4),
            12 => TEST12.get2(config, 3),
            _ => TILING13_5_1.v[(config * TILING13_5_1.l1 + subconfig) * TILING13_5_1.l2] as i32,
        };
        // (corner at the edge start, then B, C, D as in the original)
        let (p, q, bb, bq, cc, cq, dd, dq) = match edge {
            0 => (0, 1, 3, 2, 7, 6, 4, 5),
            1 => (1, 2, 0, 3, 4, 7, 5, 6),
            2 => (2, 3, 1, 0, 5, 4, 6, 7),
            3 => (3, 0, 2, 1, 6, 5, 7, 4),
            4 => (4, 5, 7, 6, 3, 2, 0, 1),
            5 => (5, 6, 4, 7, 0, 3, 1, 2),
            6 => (6, 7, 5, 4, 1, 0, 2, 3),
            7 => (7, 4, 6, 5, 2, 1, 3, 0),
            8 => (0, 4, 3, 7, 2, 6, 1, 5),
            9 => (1, 5, 0, 4, 3, 7, 2, 6),
            10 => (2, 6, 1, 5, 0, 4, 3, 7),
            _ => (3, 7, 2, 6, 1, 5, 0, 4),
        };
        let t = v[p] / (v[p] - v[q] + EPS);
        at = 0.0;
        bt = v[bb] + (v[bq] - v[bb]) * t;
        ct = v[cc] + (v[cq] - v[cc]) * t;
        dt = v[dd] + (v[dq] - v[dd]) * t;
    }
    let mut test = 0;
    if at >= 0.0 {
        test += 1;
    }
    if bt >= 0.0 {
        test += 2;
    }
    if ct >= 0.0 {
        test += 4;
    }
    if dt >= 0.0 {
        test += 8;
    }
    match test {
        5 => {
            if at * ct - bt * dt < EPS {
                return s > 0;
            }
            // falls through in the original: returns 0 (false)
            false
        }
        10 => {
            if at * ct - bt * dt >= EPS {
                return s > 0;
            }
            false
        }
        7 | 11 | 13 | 14 | 15 => s < 0,
        _ => s > 0,
    }
}

/// The triangles of a cube with iso-subtracted corner values `v` (skimage order) and case
/// index `index`, as edge codes (`0..=12`), three per triangle, in the tables' order.
/// Empty for the cases without a surface.
pub(crate) fn tiling(v: &[f64; 8], index: usize) -> &'static [i8] {
    let case = CASES.get2(index, 0);
    if case <= 0 {
        return &[];
    }
    let config = CASES.get2(index, 1) as usize;
    match case {
        1 => TILING1.row2(config, 1),
        2 => TILING2.row2(config, 2),
        3 => {
            if test_face(v, TEST3.get1(config)) {
                TILING3_2.row2(config, 4)
            } else {
                TILING3_1.row2(config, 2)
            }
        }
        4 => {
            if test_internal(v, case, config, 0, TEST4.get1(config)) {
                TILING4_1.row2(config, 2)
            } else {
                TILING4_2.row2(config, 6)
            }
        }
        5 => TILING5.row2(config, 3),
        6 => {
            if test_face(v, TEST6.get2(config, 0)) {
                TILING6_2.row2(config, 5)
            } else if test_internal(v, case, config, 0, TEST6.get2(config, 1)) {
                TILING6_1_1.row2(config, 3)
            } else {
                TILING6_1_2.row2(config, 9)
            }
        }
        7 => {
            let mut sub = 0;
            if test_face(v, TEST7.get2(config, 0)) {
                sub += 1;
            }
            if test_face(v, TEST7.get2(config, 1)) {
                sub += 2;
            }
            if test_face(v, TEST7.get2(config, 2)) {
                sub += 4;
            }
            match sub {
                0 => TILING7_1.row2(config, 3),
                1 => TILING7_2.row3(config, 0, 5),
                2 => TILING7_2.row3(config, 1, 5),
                3 => TILING7_3.row3(config, 0, 9),
                4 => TILING7_2.row3(config, 2, 5),
                5 => TILING7_3.row3(config, 1, 9),
                6 => TILING7_3.row3(config, 2, 9),
                _ => {
                    if test_internal(v, case, config, sub, TEST7.get2(config, 3)) {
                        TILING7_4_2.row2(config, 9)
                    } else {
                        TILING7_4_1.row2(config, 5)
                    }
                }
            }
        }
        8 => TILING8.row2(config, 2),
        9 => TILING9.row2(config, 4),
        10 => {
            if test_face(v, TEST10.get2(config, 0)) {
                if test_face(v, TEST10.get2(config, 1)) {
                    TILING10_1_1_.row2(config, 4)
                } else {
                    TILING10_2.row2(config, 8)
                }
            } else if test_face(v, TEST10.get2(config, 1)) {
                TILING10_2_.row2(config, 8)
            } else if test_internal(v, case, config, 0, TEST10.get2(config, 2)) {
                TILING10_1_1.row2(config, 4)
            } else {
                TILING10_1_2.row2(config, 8)
            }
        }
        11 => TILING11.row2(config, 4),
        12 => {
            if test_face(v, TEST12.get2(config, 0)) {
                if test_face(v, TEST12.get2(config, 1)) {
                    TILING12_1_1_.row2(config, 4)
                } else {
                    TILING12_2.row2(config, 8)
                }
            } else if test_face(v, TEST12.get2(config, 1)) {
                TILING12_2_.row2(config, 8)
            } else if test_internal(v, case, config, 0, TEST12.get2(config, 2)) {
                TILING12_1_1.row2(config, 4)
            } else {
                TILING12_1_2.row2(config, 8)
            }
        }
        13 => {
            let mut sub = 0;
            for k in 0..6 {
                if test_face(v, TEST13.get2(config, k)) {
                    sub += 1 << k;
                }
            }
            let sub = SUBCONFIG13.get1(sub) as usize;
            match sub {
                0 => TILING13_1.row2(config, 4),
                1..=6 => TILING13_2.row3(config, sub - 1, 6),
                7..=18 => TILING13_3.row3(config, sub - 7, 10),
                19..=22 => TILING13_4.row3(config, sub - 19, 12),
                23..=26 => {
                    let s = sub - 23;
                    if test_internal(v, case, config, s, TEST13.get2(config, 6)) {
                        TILING13_5_1.row3(config, s, 6)
                    } else {
                        TILING13_5_2.row3(config, s, 10)
                    }
                }
                27..=38 => TILING13_3_.row3(config, sub - 27, 10),
                39..=44 => TILING13_2_.row3(config, sub - 39, 6),
                45 => TILING13_1_.row2(config, 4),
                _ => &[],
            }
        }
        14 => TILING14.row2(config, 4),
        _ => &[],
    }
}
