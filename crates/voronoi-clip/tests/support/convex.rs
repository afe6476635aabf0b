//! A brute-force oracle for the clip in a convex domain (issue 16): the cell of site `i` is the
//! intersection of the domain's half-spaces with the bisector half-spaces of every other site,
//! computed here independently of `voronoi-clip` (no Delaunay triangulation, no symbolic
//! perturbation, no cones from the site): a convex polytope as faces over shared vertex ids,
//! cut by one plane after the other, in exact rational arithmetic. Each vertex is classified
//! exactly once per plane and each cut edge gets one new vertex, so the polytope stays a
//! closed convex polytope; its moments are summed in `f64` from the rounded vertices
//! (`regularity::Moments3`, accurate to rounding).
#![allow(dead_code)]

use glam::DVec3;
use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{ToPrimitive, Zero};
use regularity::Moments3;
use std::collections::HashMap;

type Q = BigRational;

fn q(x: f64) -> Q {
    Q::from_float(x).expect("finite input")
}

/// A point with exact rational coordinates and its rounding.
#[derive(Clone, Debug)]
struct P {
    x: [Q; 3],
    f: DVec3,
}

impl P {
    fn new(x: [Q; 3]) -> P {
        let f = DVec3::new(
            x[0].to_f64().unwrap_or(f64::NAN),
            x[1].to_f64().unwrap_or(f64::NAN),
            x[2].to_f64().unwrap_or(f64::NAN),
        );
        P { x, f }
    }
    fn of(p: DVec3) -> P {
        P {
            x: [q(p.x), q(p.y), q(p.z)],
            f: p,
        }
    }
}

/// A closed convex polytope: vertices and faces (vertex ids, counter-clockwise seen from
/// outside).
#[derive(Clone, Debug)]
pub struct Polytope {
    v: Vec<P>,
    faces: Vec<Vec<usize>>,
}

/// The half-space `g(x) = (x_j - x_i) . (2x - x_i - x_j) <= 0` (closer to `x_i`), exactly.
struct Half {
    n: [Q; 3],
    c: Q,
    nf: DVec3,
    xi: DVec3,
    xj: DVec3,
}

impl Half {
    fn new(xi: DVec3, xj: DVec3) -> Half {
        let n = [q(xj.x) - q(xi.x), q(xj.y) - q(xi.y), q(xj.z) - q(xi.z)];
        let s = [q(xj.x) + q(xi.x), q(xj.y) + q(xi.y), q(xj.z) + q(xi.z)];
        let c = &n[0] * &s[0] + &n[1] * &s[1] + &n[2] * &s[2];
        Half {
            n,
            c,
            nf: xj - xi,
            xi,
            xj,
        }
    }
    /// `g` at `p`, exactly.
    fn g(&self, p: &P) -> Q {
        let two = Q::from_integer(BigInt::from(2));
        (&self.n[0] * &p.x[0] + &self.n[1] * &p.x[1] + &self.n[2] * &p.x[2]) * two - &self.c
    }
    /// Certainly `g < 0` at `p` (a cheap `f64` test with a generous bound: the rounded
    /// vertex is within `1e-15 |p|` of the exact one).
    fn surely_inside(&self, p: &P) -> bool {
        let g = self.nf.dot((p.f - self.xi) + (p.f - self.xj));
        let scale =
            p.f.abs().max_element() + self.xi.abs().max_element() + self.xj.abs().max_element();
        g < -1e-12 * self.nf.length() * (scale + 1.0)
    }
}

impl Polytope {
    /// The polytope bounded by a closed outward triangle mesh (convex, else meaningless).
    pub fn from_mesh(v: &[DVec3], t: &[[u32; 3]]) -> Polytope {
        Polytope {
            v: v.iter().map(|&p| P::of(p)).collect(),
            faces: t
                .iter()
                .map(|f| f.iter().map(|&k| k as usize).collect())
                .collect(),
        }
    }

    fn live(&self) -> Vec<usize> {
        let mut ids: Vec<usize> = self.faces.iter().flatten().copied().collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    }

    /// Keeps the part where `h`'s `g <= 0`.
    fn cut(&mut self, h: &Half) {
        let live = self.live();
        if live.iter().all(|&k| h.surely_inside(&self.v[k])) {
            return;
        }
        let mut g: HashMap<usize, Q> = HashMap::new();
        for &k in &live {
            g.insert(k, h.g(&self.v[k]));
        }
        let zero = Q::zero();
        let inside = |k: usize| g[&k] <= zero;
        if live.iter().all(|&k| inside(k)) {
            return;
        }
        if live.iter().all(|&k| !inside(k)) {
            self.faces.clear();
            return;
        }
        let mut made: HashMap<(usize, usize), usize> = HashMap::new();
        // the cap edge of each cut face, from where the face enters to where it leaves
        let mut next: HashMap<usize, usize> = HashMap::new();
        let mut faces = Vec::new();
        for f in &self.faces {
            let m = f.len();
            let mut out: Vec<usize> = Vec::new();
            let (mut enter, mut leave) = (None, None);
            for k in 0..m {
                let (a, b) = (f[k], f[(k + 1) % m]);
                let (ia, ib) = (inside(a), inside(b));
                if ia {
                    out.push(a);
                }
                if ia != ib {
                    let key = (a.min(b), a.max(b));
                    let id = match made.get(&key) {
                        Some(&id) => id,
                        None => {
                            let (p, r) = (&self.v[key.0], &self.v[key.1]);
                            let (gp, gr) = (&g[&key.0], &g[&key.1]);
                            let t = gp / (gp - gr);
                            let x = [0, 1, 2].map(|c| &p.x[c] + (&r.x[c] - &p.x[c]) * &t);
                            self.v.push(P::new(x));
                            made.insert(key, self.v.len() - 1);
                            self.v.len() - 1
                        }
                    };
                    out.push(id);
                    if ia {
                        assert!(leave.is_none(), "oracle: a face leaves twice");
                        leave = Some(id);
                    } else {
                        assert!(enter.is_none(), "oracle: a face enters twice");
                        enter = Some(id);
                    }
                }
            }
            if let (Some(l), Some(e)) = (leave, enter) {
                // the face runs ... -> l (leaves) ... e (enters) ...; the cap, seen from
                // outside through the plane, runs e -> l
                next.insert(e, l);
            }
            if out.len() >= 3 {
                faces.push(out);
            }
        }
        if let Some(&s) = next.keys().min() {
            let mut cap = vec![s];
            let mut c = s;
            while let Some(&d) = next.get(&c) {
                if d == s {
                    break;
                }
                cap.push(d);
                c = d;
                assert!(cap.len() <= next.len(), "oracle: the cap does not close");
            }
            assert_eq!(
                cap.len(),
                next.len(),
                "oracle: the cut's cap is not one loop"
            );
            if cap.len() >= 3 {
                faces.push(cap);
            }
        }
        self.faces = faces;
    }

    /// Moments about `origin`, from the rounded vertices.
    pub fn moments(&self, origin: DVec3) -> Moments3 {
        let mut m = Moments3::ZERO;
        for f in &self.faces {
            let p0 = self.v[f[0]].f - origin;
            for k in 1..f.len() - 1 {
                m.add_tet(p0, self.v[f[k]].f - origin, self.v[f[k + 1]].f - origin);
            }
        }
        m
    }
}

/// The cell of site `i` among `sites` in the convex domain of the mesh: its moments about
/// the site. Equal sites: the lowest index keeps the cell (as `delaunay3` reports duplicates).
/// The fast `f64` clip of [`cell_f64`] where its cuts stay consistent, else the exact one.
pub fn cell(v: &[DVec3], t: &[[u32; 3]], sites: &[DVec3], i: usize) -> Moments3 {
    cell_f64(v, t, sites, i).unwrap_or_else(|| cell_exact(v, t, sites, i))
}

/// [`cell`] in exact rational arithmetic (slow: seconds for a few dozen sites).
pub fn cell_exact(v: &[DVec3], t: &[[u32; 3]], sites: &[DVec3], i: usize) -> Moments3 {
    let mut p = Polytope::from_mesh(v, t);
    let live = for_each_other(sites, i, |xj| {
        p.cut(&Half::new(sites[i], xj));
        Some(!p.faces.is_empty())
    });
    match live {
        Some(true) => p.moments(sites[i]),
        _ => Moments3::ZERO,
    }
}

/// Calls `cut` with every other site of `i` (equal sites: the lowest index keeps the cell)
/// until it answers `Some(false)` (the cell is empty) or `None` (the cut failed); returns
/// `Some(true)` when every cut left a non-empty cell, `Some(false)` for an empty one, `None`
/// on failure.
fn for_each_other(
    sites: &[DVec3],
    i: usize,
    mut cut: impl FnMut(DVec3) -> Option<bool>,
) -> Option<bool> {
    let xi = sites[i];
    for (j, &xj) in sites.iter().enumerate() {
        if j == i {
            continue;
        }
        if xj == xi {
            if j < i {
                return Some(false);
            }
            continue;
        }
        if !cut(xj)? {
            return Some(false);
        }
    }
    Some(true)
}

/// [`cell`] in `f64`: a vertex within `2e-13 |x_j - x_i|` of a bisector (a distance of
/// `1e-13`) counts as on it and is kept, so that cuts by nearly equal planes leave the first
/// cut's cap alone (the volume moves by at most that distance times the cap's area). `None`
/// when rounding still made a cut inconsistent (a face crossing the plane more than twice).
pub fn cell_f64(v: &[DVec3], t: &[[u32; 3]], sites: &[DVec3], i: usize) -> Option<Moments3> {
    let xi = sites[i];
    let mut pv: Vec<DVec3> = v.to_vec();
    let mut faces: Vec<Vec<usize>> = t
        .iter()
        .map(|f| f.iter().map(|&k| k as usize).collect())
        .collect();
    let live = for_each_other(sites, i, |xj| {
        let n = xj - xi;
        let tol = 2e-13 * n.length();
        let g: Vec<f64> = pv
            .iter()
            .map(|&x| {
                let g = n.dot((x - xi) + (x - xj));
                if g > 0.0 && g <= tol {
                    0.0
                } else {
                    g
                }
            })
            .collect();
        faces = cut_f64(&mut pv, &faces, &g)?;
        Some(!faces.is_empty())
    })?;
    let mut m = Moments3::ZERO;
    if live {
        for f in &faces {
            for k in 1..f.len() - 1 {
                m.add_tet(pv[f[0]] - xi, pv[f[k]] - xi, pv[f[k + 1]] - xi);
            }
        }
    }
    Some(m)
}

/// One cut of [`cell_f64`]: the faces where `g <= 0`, and the cap; `None` when inconsistent.
fn cut_f64(pv: &mut Vec<DVec3>, faces: &[Vec<usize>], g: &[f64]) -> Option<Vec<Vec<usize>>> {
    let mut made: HashMap<(usize, usize), usize> = HashMap::new();
    let mut next: HashMap<usize, usize> = HashMap::new();
    let mut out_faces = Vec::new();
    for f in faces {
        let m = f.len();
        let mut out = Vec::new();
        let (mut enter, mut leave) = (None, None);
        for k in 0..m {
            let (a, b) = (f[k], f[(k + 1) % m]);
            let (ia, ib) = (g[a] <= 0.0, g[b] <= 0.0);
            if ia {
                out.push(a);
            }
            if ia != ib {
                let key = (a.min(b), a.max(b));
                let id = *made.entry(key).or_insert_with(|| {
                    let (p, q) = (pv[key.0], pv[key.1]);
                    pv.push(p + (q - p) * (g[key.0] / (g[key.0] - g[key.1])));
                    pv.len() - 1
                });
                out.push(id);
                let slot = if ia { &mut leave } else { &mut enter };
                if slot.replace(id).is_some() {
                    return None;
                }
            }
        }
        if let (Some(l), Some(e)) = (leave, enter) {
            next.insert(e, l);
        }
        if out.len() >= 3 {
            out_faces.push(out);
        }
    }
    if let Some(&s) = next.keys().min() {
        let mut cap = vec![s];
        let mut c = s;
        while let Some(&d) = next.get(&c) {
            if d == s {
                break;
            }
            cap.push(d);
            c = d;
            if cap.len() > next.len() {
                return None;
            }
        }
        if cap.len() != next.len() {
            return None;
        }
        if cap.len() >= 3 {
            out_faces.push(cap);
        }
    }
    // g was evaluated on the old vertices only: new ones are on the plane
    Some(out_faces)
}
