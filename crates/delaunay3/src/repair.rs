//! Repair of a triangulation whose points moved a little (the warm start of
//! [`Triangulation::update`]): Lawson's flips (2-3 across a facet whose union is convex, 3-2
//! around an edge of degree 3) on every facet that is not locally Delaunay, decided by the
//! exact predicates with the insertion's perturbation. It gives up (the caller rebuilds) on
//! anything it does not handle: an inverted tetrahedron, a bad facet on the hull, a
//! degenerate (coplanar) flip configuration, a facet it cannot flip when the queue empties.
//! Every tetrahedron a flip makes is positively oriented by construction and its facets go on
//! the queue, so when the queue empties every facet that changed has been tested; [`move_to`]
//! tests the tetrahedra around every vertex it moves, and in debug builds the whole result is
//! validated.

use geom_predicates::{insphere_sos_lex, orient3d, Sign};

use crate::insert::{enc, face_of, tet_of, Tet};
use crate::validate::face_verts;
use crate::{Triangulation, INF};

/// A face of a new tetrahedron glued to face `.1` of new tetrahedron `.0`, or to an outside
/// neighbour (encoded `tet << 2 | face`).
#[derive(Clone, Copy)]
enum Link {
    Inner(usize, usize),
    Outside(u32),
}

/// Flips per bad tetrahedron found before giving up (Lawson's flips terminate for Delaunay
/// repair in practice; the cap guards against cycling on inputs we do not foresee).
const FLIPS_PER_BAD: usize = 64;

struct Repair<'a> {
    t: &'a mut Triangulation,
    dead: Vec<u32>,
    is_dead: Vec<bool>,
    stack: Vec<(u32, usize)>,
    /// Finite tetrahedra made minus removed (a 2-3 flip adds one, a 3-2 removes one).
    finite_delta: isize,
}

impl Repair<'_> {
    fn p(&self, v: u32) -> glam::DVec3 {
        self.t.points[v as usize]
    }

    fn tet(&self, t: u32) -> Tet {
        self.t.tets[t as usize]
    }

    fn finite(&self, t: u32) -> bool {
        !self.tet(t).v.contains(&INF)
    }

    /// Whether the facet `(t, f)` between two finite tetrahedra is not locally Delaunay (the
    /// hull's facets are left to the caller's final check).
    fn bad(&self, t: u32, f: usize) -> bool {
        let x = self.tet(t);
        let w = self.tet(tet_of(x.n[f])).v[face_of(x.n[f])];
        if !self.finite(t) || w == INF {
            return false;
        }
        let v = x.v.map(|v| self.p(v));
        insphere_sos_lex([v[0], v[1], v[2], v[3], self.p(w)]) != Sign::Negative
    }

    /// Replaces the tetrahedra `old` by positively oriented tetrahedra on `new` (same union),
    /// gluing them to each other and to the old ones' outside neighbours. `false` (nothing
    /// changed) when a new tetrahedron is flat or the new tetrahedra's boundary is not the old
    /// ones' (a flip this module did not mean).
    fn replace(&mut self, old: &[u32], new: &[[u32; 4]]) -> bool {
        let mut oriented = Vec::with_capacity(new.len());
        for &v in new {
            let s = orient3d(self.p(v[0]), self.p(v[1]), self.p(v[2]), self.p(v[3]));
            match s {
                Sign::Positive => oriented.push(v),
                Sign::Negative => oriented.push([v[1], v[0], v[2], v[3]]),
                Sign::Zero => return false,
            }
        }
        let Some(links) = self.links(old, &oriented) else {
            return false;
        };
        self.finite_delta += oriented.len() as isize - old.len() as isize;
        let mut ids: Vec<u32> = old.to_vec();
        while ids.len() < oriented.len() {
            ids.push(self.alloc());
        }
        for &o in &ids[oriented.len()..] {
            self.is_dead[o as usize] = true;
            self.dead.push(o);
        }
        ids.truncate(oriented.len());
        for (k, &id) in ids.iter().enumerate() {
            self.t.tets[id as usize] = Tet {
                v: oriented[k],
                n: [0; 4],
            };
        }
        for (k, &id) in ids.iter().enumerate() {
            for f in 0..4 {
                let e = match links[k][f] {
                    Link::Inner(j, g) => enc(ids[j], g),
                    Link::Outside(e) => {
                        self.t.tets[tet_of(e) as usize].n[face_of(e)] = enc(id, f);
                        e
                    }
                };
                self.t.tets[id as usize].n[f] = e;
                self.stack.push((id, f));
            }
            for &v in &oriented[k] {
                if v != INF {
                    self.t.vtet[v as usize] = id;
                }
            }
        }
        true
    }

    /// What each face of the new tetrahedra is glued to: another new one's face, or the outside
    /// neighbour of the old ones across the same vertex set. `None` unless the new boundary is
    /// exactly the old one (each outside face used once, each inner face shared by two).
    fn links(&self, old: &[u32], new: &[[u32; 4]]) -> Option<Vec<[Link; 4]>> {
        let mut outside: Vec<([u32; 3], u32, bool)> = Vec::with_capacity(6);
        for &o in old {
            let x = self.tet(o);
            for f in 0..4 {
                if !old.contains(&tet_of(x.n[f])) {
                    outside.push((face_verts(x.v, f), x.n[f], false));
                }
            }
        }
        let mut links = vec![[Link::Outside(0); 4]; new.len()];
        for (k, v) in new.iter().enumerate() {
            for (f, link) in links[k].iter_mut().enumerate() {
                let key = face_verts(*v, f);
                let inner = (0..new.len()).filter(|&j| j != k).find_map(|j| {
                    (0..4)
                        .find(|&g| face_verts(new[j], g) == key)
                        .map(|g| (j, g))
                });
                *link = match inner {
                    Some((j, g)) => Link::Inner(j, g),
                    None => {
                        let o = outside.iter_mut().find(|o| o.0 == key && !o.2)?;
                        o.2 = true;
                        Link::Outside(o.1)
                    }
                };
            }
        }
        outside.iter().all(|o| o.2).then_some(links)
    }

    fn alloc(&mut self) -> u32 {
        if let Some(t) = self.dead.pop() {
            self.is_dead[t as usize] = false;
            return t;
        }
        self.t.tets.push(Tet::default());
        self.is_dead.push(false);
        (self.t.tets.len() - 1) as u32
    }

    /// Flips the bad facet `(t, f)`: 2-3 when the two tetrahedra's union is convex, 3-2 around
    /// an edge of the facet shared by exactly three tetrahedra when that removes it. `None`:
    /// degenerate, give up; `Some(false)`: not flippable now.
    fn flip(&mut self, t: u32, f: usize) -> Option<bool> {
        let x = self.tet(t);
        let (u, g) = (tet_of(x.n[f]), face_of(x.n[f]));
        let d = x.v[f];
        let e = self.tet(u).v[g];
        let abc = face_verts(x.v, f);
        let side = |s: &Self, a: u32, b: u32| orient3d(s.p(a), s.p(b), s.p(d), s.p(e));
        let signs = [
            side(self, abc[0], abc[1]),
            side(self, abc[1], abc[2]),
            side(self, abc[2], abc[0]),
        ];
        if signs.contains(&Sign::Zero) {
            return None;
        }
        if signs[0] == signs[1] && signs[1] == signs[2] {
            let [a, b, c] = abc;
            return self
                .replace(&[t, u], &[[a, b, d, e], [b, c, d, e], [c, a, d, e]])
                .then_some(true)
                .or(None);
        }
        // the edge whose sign differs: segment de passes beyond it; 3-2 if its degree is 3
        for k in 0..3 {
            let (a, b) = (abc[k], abc[(k + 1) % 3]);
            let c = abc[(k + 2) % 3];
            if signs[k] == signs[(k + 1) % 3] || signs[k] == signs[(k + 2) % 3] {
                continue;
            }
            // the tetrahedron across t's face abd (opposite c)
            let fc = x.v.iter().position(|&v| v == c).expect("c in t");
            let w = tet_of(x.n[fc]);
            let wv = self.tet(w).v;
            if !(self.finite(w) && wv.contains(&a) && wv.contains(&b) && wv.contains(&e)) {
                return Some(false);
            }
            return self
                .replace(&[t, u, w], &[[c, d, e, a], [c, d, e, b]])
                .then_some(true)
                .or(None);
        }
        Some(false)
    }

    /// Runs the queue; `false` when it gives up. A bad facet that cannot be flipped yet is put
    /// aside and retried once the queue empties, as long as flips happened in between.
    fn run(&mut self, budget: usize) -> bool {
        let mut flips = 0;
        let mut aside: Vec<(u32, usize)> = Vec::new();
        loop {
            let before = flips;
            while let Some((t, f)) = self.stack.pop() {
                if self.is_dead[t as usize] || !self.finite(t) || !self.bad(t, f) {
                    continue;
                }
                match self.flip(t, f) {
                    None => return false,
                    Some(false) => aside.push((t, f)),
                    Some(true) => {
                        flips += 1;
                        if flips > budget {
                            return false;
                        }
                    }
                }
            }
            aside.retain(|&(t, f)| !self.is_dead[t as usize] && self.bad(t, f));
            if aside.is_empty() {
                return true;
            }
            if flips == before {
                return false;
            }
            self.stack.append(&mut aside);
        }
    }

    /// Moves the last live tetrahedra into the holes the flips left
    /// ([`Triangulation::fill_holes`], as a build's end does), keeping `vtet` and the finite
    /// count.
    fn compact(self) {
        let Repair {
            t,
            mut dead,
            finite_delta,
            ..
        } = self;
        dead.sort_unstable();
        for (from, to) in t.fill_holes(t.tets.len(), &dead) {
            for v in t.tets[to as usize].v {
                if v != INF && t.vtet[v as usize] == from {
                    t.vtet[v as usize] = to;
                }
            }
        }
        t.n_finite = t
            .n_finite
            .checked_add_signed(finite_delta)
            .expect("finite count");
    }
}

/// Flips the tetrahedra `bad` (those failing the geometric test; none inverted) and their
/// successors until every facet between finite tetrahedra is locally Delaunay. `false` when it
/// gave up (the triangulation is then unusable and must be rebuilt).
pub(crate) fn repair(t: &mut Triangulation, bad: &[u32]) -> bool {
    let n = t.tets.len();
    let stack = bad
        .iter()
        .flat_map(|&b| (0..4).map(move |f| (b, f)))
        .collect();
    let mut r = Repair {
        t,
        dead: Vec::new(),
        is_dead: vec![false; n],
        stack,
        finite_delta: 0,
    };
    let ok = r.run(FLIPS_PER_BAD * bad.len().max(1));
    r.compact();
    ok
}

/// Rounds of [`move_to`] before giving up.
const ROUNDS: usize = 12;
/// Halvings of a vertex's move within a round before it stays where it was.
const HALVINGS: usize = 8;

/// [`check_geometry`](crate::validate) of the tetrahedra around `verts`, classified as
/// [`crate::validate::failing`] classifies the whole triangulation.
fn failing_around(t: &Triangulation, verts: &[u32]) -> crate::validate::Failing {
    let mut tets = Vec::new();
    for &v in verts {
        t.incident_tets(v, &mut tets);
    }
    tets.sort_unstable();
    tets.dedup();
    crate::validate::classify(t, tets.into_iter())
}

/// Moves the vertices from `old` (where the triangulation is Delaunay) to `target` (where it
/// is now, with `first` failing the exact test), in rounds: every vertex not there yet moves to
/// its target, the vertices of tetrahedra that would invert go only part of the way (halved, at
/// worst staying where they were, where everything was positive), and flips make the
/// triangulation Delaunay for the positions reached. After the first full test only the
/// tetrahedra around moved vertices and those the flips make are tested, which covers every
/// tetrahedron that changed. `true` once every vertex is at its target; `false` (rebuild) on
/// the hull, a degenerate flip, or after [`ROUNDS`].
pub(crate) fn move_to(
    t: &mut Triangulation,
    old: Vec<glam::DVec3>,
    target: &[glam::DVec3],
    first: crate::validate::Failing,
) -> bool {
    use crate::validate::Failing;
    let mut cur = old;
    let mut frac = vec![1.0f64; cur.len()];
    let mut state = first;
    for _ in 0..ROUNDS {
        let mut changed: Vec<u32> = Vec::new();
        let mut tries = 0;
        let mut bad: Vec<u32> = Vec::new();
        loop {
            match state {
                Failing::None => break,
                Failing::Other => return false,
                Failing::Bad { inverted, facets } if inverted.is_empty() => {
                    bad.extend(facets);
                    break;
                }
                Failing::Bad {
                    inverted: inv,
                    facets,
                } => {
                    bad.extend(facets);
                    tries += 1;
                    if tries > HALVINGS + 4 {
                        return false;
                    }
                    let mut moved = Vec::new();
                    for &ti in &inv {
                        for v in t.tets[ti as usize].v {
                            let i = v as usize;
                            frac[i] = if tries > HALVINGS { 0.0 } else { frac[i] * 0.5 };
                            t.points[i] = if frac[i] == 0.0 {
                                cur[i]
                            } else {
                                cur[i] + (target[i] - cur[i]) * frac[i]
                            };
                            moved.push(v);
                        }
                    }
                    state = failing_around(t, &moved);
                    changed.extend(moved);
                }
            }
        }
        bad.sort_unstable();
        bad.dedup();
        if !bad.is_empty() && !repair(t, &bad) {
            return false;
        }
        // Delaunay for the positions reached; the held-back vertices go on next round
        changed.sort_unstable();
        changed.dedup();
        let held: Vec<u32> = changed
            .into_iter()
            .filter(|&v| frac[v as usize] < 1.0)
            .collect();
        if held.is_empty() {
            debug_assert!(
                crate::validate::holds(t),
                "repair left a bad tetrahedron: {:?}",
                t.validate()
            );
            return true;
        }
        for &v in &held {
            let i = v as usize;
            cur[i] = t.points[i];
            t.points[i] = target[i];
            frac[i] = 1.0;
        }
        state = failing_around(t, &held);
    }
    false
}
