//! Exhaustive, exact validity check of a triangulation.

use crate::insert::{enc, face_of, tet_of};
use crate::Triangulation;
use crate::INF;
use geom_predicates::{insphere_sos_lex, orient3d, Sign};
use glam::DVec3;
use rayon::prelude::*;

/// A violated invariant (the first found, by tetrahedron index).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ValidationError {
    /// A tetrahedron repeats a vertex or references a point that does not exist.
    BadVertices {
        /// The tetrahedron.
        tet: u32,
    },
    /// `neighbor(neighbor(t, f))` is not `t`, or the two do not share the face.
    NotMutual {
        /// The tetrahedron.
        tet: u32,
        /// Its face.
        face: usize,
    },
    /// A finite tetrahedron is not positively oriented (exact `orient3d`).
    NotPositive {
        /// The tetrahedron.
        tet: u32,
    },
    /// An infinite tetrahedron's facet faces inwards.
    BadHullOrientation {
        /// The infinite tetrahedron.
        tet: u32,
    },
    /// The vertex opposite a face lies in the (perturbed) circumsphere of the tetrahedron.
    NotDelaunay {
        /// The tetrahedron.
        tet: u32,
        /// The face across which the check failed.
        face: usize,
        /// The offending vertex.
        vertex: u32,
    },
    /// The hull is not convex across an edge (with the same perturbation).
    NotConvex {
        /// The infinite tetrahedron.
        tet: u32,
        /// Its face.
        face: usize,
    },
    /// A point that is not a recorded duplicate is not a vertex, or a duplicate is wrong.
    MissingVertex {
        /// The point.
        point: u32,
    },
    /// `vertex_tet(v)` does not contain `v`.
    BadVertexTet {
        /// The vertex.
        vertex: u32,
    },
    /// V - E + F - T != 0 for the triangulation of the 3-sphere (infinite vertex included).
    Euler {
        /// Vertices (with the infinite one).
        v: usize,
        /// Edges.
        e: usize,
        /// Faces.
        f: usize,
        /// Tetrahedra.
        t: usize,
    },
}

impl std::fmt::Display for ValidationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "invalid triangulation: {self:?}")
    }
}

impl std::error::Error for ValidationError {}

/// The sorted vertices of face `f` (opposite `v[f]`) of a tetrahedron.
pub(crate) fn face_verts(v: [u32; 4], f: usize) -> [u32; 3] {
    let mut out = [0; 3];
    let mut k = 0;
    for i in 0..4 {
        if i != f {
            out[k] = v[i];
            k += 1;
        }
    }
    out.sort_unstable();
    out
}

/// The combinatorial invariants of tetrahedron `ti`: distinct vertices in range, mutual
/// neighbours sharing the face.
fn check_combinatorics(t: &Triangulation, ti: usize) -> Result<(), ValidationError> {
    let (n, nt) = (t.points().len(), t.num_tets());
    let tet = ti as u32;
    let v = t.tet(tet);
    for i in 0..4 {
        if v[i] != INF && v[i] as usize >= n {
            return Err(ValidationError::BadVertices { tet });
        }
        for j in i + 1..4 {
            if v[i] == v[j] {
                return Err(ValidationError::BadVertices { tet });
            }
        }
    }
    for f in 0..4 {
        let e = t.raw_neighbors(ti)[f];
        let (m, g) = (tet_of(e), face_of(e));
        if m as usize >= nt || t.raw_neighbors(m as usize)[g] != enc(tet, f) {
            return Err(ValidationError::NotMutual { tet, face: f });
        }
        if face_verts(v, f) != face_verts(t.tet(m), g) {
            return Err(ValidationError::NotMutual { tet, face: f });
        }
    }
    Ok(())
}

/// The geometric invariants of tetrahedron `ti` (exact predicates, the insertion's
/// perturbation): a finite one positive and locally Delaunay across its finite faces; an
/// infinite one's facet facing outwards and the hull locally convex across its edges. With the
/// combinatorics valid, these hold for every tetrahedron exactly when the triangulation is the
/// (perturbed, hence unique) Delaunay triangulation of its points (the local Delaunay lemma).
fn check_geometry(t: &Triangulation, ti: usize) -> Result<(), ValidationError> {
    check_geometry_faces(t, ti, true)
}

/// [`check_geometry`], testing a facet between two finite tetrahedra from both sides
/// (`both`) or only from the lower-numbered one (a scan of every tetrahedron: half the
/// `insphere` calls, the same verdict on the whole).
fn check_geometry_faces(t: &Triangulation, ti: usize, both: bool) -> Result<(), ValidationError> {
    let pts = t.points();
    let p = |v: u32| pts[v as usize];
    let tet = ti as u32;
    let v = t.tet(tet);
    match v.iter().position(|&x| x == INF) {
        None => {
            if orient3d(p(v[0]), p(v[1]), p(v[2]), p(v[3])) != Sign::Positive {
                return Err(ValidationError::NotPositive { tet });
            }
            for f in 0..4 {
                let m = t.neighbor(tet, f);
                let w = t.tet(m)[t.neighbor_face(tet, f)];
                if w == INF || (!both && m < tet) {
                    continue;
                }
                let s = insphere_sos_lex([p(v[0]), p(v[1]), p(v[2]), p(v[3]), p(w)]);
                if s != Sign::Negative {
                    return Err(ValidationError::NotDelaunay {
                        tet,
                        face: f,
                        vertex: w,
                    });
                }
            }
        }
        Some(k) => {
            let sub = |q: DVec3| {
                let mut c = [DVec3::ZERO; 4];
                for i in 0..4 {
                    c[i] = if i == k { q } else { p(v[i]) };
                }
                orient3d(c[0], c[1], c[2], c[3])
            };
            // the finite tetrahedron behind the facet: its apex is inside
            let m = t.neighbor(tet, k);
            let apex = t.tet(m)[t.neighbor_face(tet, k)];
            if apex == INF || sub(p(apex)) != Sign::Negative {
                return Err(ValidationError::BadHullOrientation { tet });
            }
            // local convexity with the same perturbation as the insertion
            for f in 0..4 {
                if f == k {
                    continue;
                }
                let j = t.neighbor(tet, f);
                let w = t.tet(j)[t.neighbor_face(tet, f)];
                if w == INF {
                    return Err(ValidationError::NotConvex { tet, face: f });
                }
                let bad = match sub(p(w)) {
                    Sign::Positive => true,
                    Sign::Negative => false,
                    Sign::Zero => {
                        let mv = t.tet(m);
                        insphere_sos_lex([p(mv[0]), p(mv[1]), p(mv[2]), p(mv[3]), p(w)])
                            == Sign::Positive
                    }
                };
                if bad {
                    return Err(ValidationError::NotConvex { tet, face: f });
                }
            }
        }
    }
    Ok(())
}

/// What fails [`check_geometry`] after the points moved.
pub(crate) enum Failing {
    /// Nothing: still the Delaunay triangulation.
    None,
    /// Inverted finite tetrahedra (`inverted`, perhaps none) and tetrahedra with a facet that
    /// is not locally Delaunay (`facets`).
    Bad {
        /// Not positively oriented.
        inverted: Vec<u32>,
        /// Positive, with a bad facet.
        facets: Vec<u32>,
    },
    /// The hull.
    Other,
}

/// The warm start's test (parallel) of every tetrahedron after the points moved.
pub(crate) fn failing(t: &Triangulation) -> Failing {
    let bad: Vec<(u32, u8)> = (0..t.num_tets() as u32)
        .into_par_iter()
        .filter_map(|ti| kind(t, ti, false).map(|k| (ti, k)))
        .collect();
    from_kinds(bad)
}

/// [`failing`] of the tetrahedra `tets` only (each facet tested from both sides, since the
/// neighbours are not all in `tets`).
pub(crate) fn classify(t: &Triangulation, tets: impl Iterator<Item = u32>) -> Failing {
    from_kinds(
        tets.filter_map(|ti| kind(t, ti, true).map(|k| (ti, k)))
            .collect(),
    )
}

/// How tetrahedron `ti` fails [`check_geometry_faces`]: 0 a bad facet, 1 inverted, 2 the hull.
fn kind(t: &Triangulation, ti: u32, both: bool) -> Option<u8> {
    match check_geometry_faces(t, ti as usize, both) {
        Ok(()) => None,
        Err(ValidationError::NotDelaunay { .. }) => Some(0),
        Err(ValidationError::NotPositive { .. }) => Some(1),
        Err(_) => Some(2),
    }
}

fn from_kinds(bad: Vec<(u32, u8)>) -> Failing {
    let worst = bad.iter().map(|b| b.1).max();
    let of = |k: u8| bad.iter().filter(|b| b.1 == k).map(|b| b.0).collect();
    match worst {
        None => Failing::None,
        Some(0 | 1) => Failing::Bad {
            inverted: of(1),
            facets: of(0),
        },
        Some(_) => Failing::Other,
    }
}

/// Whether every tetrahedron passes [`check_combinatorics`] and [`check_geometry`] (parallel,
/// stops at the first failure): a repair is kept only then.
pub(crate) fn holds(t: &Triangulation) -> bool {
    (0..t.num_tets())
        .into_par_iter()
        .all(|ti| check_combinatorics(t, ti).is_ok() && check_geometry(t, ti).is_ok())
}

pub(crate) fn validate(t: &Triangulation) -> Result<(), ValidationError> {
    let pts = t.points();
    let n = pts.len();
    let nt = t.num_tets();
    let p = |v: u32| pts[v as usize];
    let check_tet = |ti: usize| -> Result<(), ValidationError> {
        check_combinatorics(t, ti)?;
        check_geometry(t, ti)
    };
    let first_err = (0..nt)
        .into_par_iter()
        .filter_map(|ti| check_tet(ti).err().map(|e| (ti, e)))
        .min_by_key(|(ti, _)| *ti);
    if let Some((_, e)) = first_err {
        return Err(e);
    }
    // vertices
    let mut is_dup = vec![false; n];
    for d in t.duplicates() {
        if p(d.index) != p(d.of) || !t.is_vertex(d.of) {
            return Err(ValidationError::MissingVertex { point: d.index });
        }
        is_dup[d.index as usize] = true;
    }
    for v in 0..n as u32 {
        match t.vertex_tet(v) {
            None if !is_dup[v as usize] => return Err(ValidationError::MissingVertex { point: v }),
            Some(_) if is_dup[v as usize] => {
                return Err(ValidationError::MissingVertex { point: v })
            }
            Some(tt) if !t.tet(tt).contains(&v) => {
                return Err(ValidationError::BadVertexTet { vertex: v })
            }
            _ => {}
        }
    }
    // Euler characteristic of the 3-sphere: V - E + F - T = 0
    let mut edges: Vec<u64> = (0..nt as u32)
        .into_par_iter()
        .flat_map_iter(|ti| {
            let v = t.tet(ti);
            let mut out = [0u64; 6];
            let mut k = 0;
            for i in 0..4 {
                for j in i + 1..4 {
                    let (a, b) = (v[i].min(v[j]) as u64, v[i].max(v[j]) as u64);
                    out[k] = (a << 32) | b;
                    k += 1;
                }
            }
            out
        })
        .collect();
    edges.par_sort_unstable();
    edges.dedup();
    let vcount = t.num_distinct() + 1;
    let (e, f) = (edges.len(), 2 * nt);
    if vcount + f != e + nt {
        return Err(ValidationError::Euler {
            v: vcount,
            e,
            f,
            t: nt,
        });
    }
    Ok(())
}
