//! Inside flags of the Voronoi vertices (the circumcentres of the Delaunay tetrahedra):
//! breadth-first over the cells from the ghosts (outside `V`). A cell that meets no triangle
//! has one flag for all its vertices (its neighbours' if they also meet none, else read off a
//! shared vertex); a boundary cell carries the flags around its faces from the vertices it
//! shares with processed cells, toggling them at the recorded crossings.

use super::{ClipError, Crossing, Diagram, Flags, Star, Surface};
use delaunay3::{Adjacency, Triangulation};
use rayon::prelude::*;
use std::ops::RangeInclusive;

/// The flag of a Voronoi vertex or a cell not yet known.
pub(super) const UNSET: i8 = i8::MIN;

/// The largest winding number [`inside_flags`] accepts with `winding` (a surface wound more
/// often is refused as not closed).
pub(super) const WINDING_MAX: i32 = 64;

/// The inside flags of every Voronoi vertex and of every cell that meets no triangle.
///
/// With `winding`, the flags are the surface's winding numbers (any value in
/// `-WINDING_MAX..=WINDING_MAX`, see [`ClipOptions::winding`](super::ClipOptions::winding));
/// without, a flag outside `{0, 1}` means the surface is not closed.
pub(super) fn inside_flags(d: &Diagram, s: &Surface, winding: bool) -> Result<Flags, ClipError> {
    let (tri, n_real) = (&d.tri, d.n_real);
    let n_pts = tri.points().len();
    let range = if winding {
        -WINDING_MAX..=WINDING_MAX
    } else {
        0..=1
    };
    let mut f = Flags {
        chi: vec![UNSET; tri.num_tets()],
        cell_chi: vec![UNSET; n_pts],
        processed: vec![false; n_pts],
    };
    let mut queue: Vec<u32> = Vec::new();
    for g in n_real..n_pts as u32 {
        if tri.is_vertex(g) {
            f.processed[g as usize] = true;
            f.cell_chi[g as usize] = 0;
            queue.push(g);
        }
    }
    let rel = relative_all(d, s).map_err(|e| d.input_error(e))?;
    let mut head = 0;
    while head < queue.len() {
        let c = queue[head];
        head += 1;
        if s.boundary.get(c as usize).copied().unwrap_or(false) {
            continue; // its neighbours were handled when it was processed
        }
        for &nb in d.adj.of(c) {
            if f.processed[nb as usize] || nb >= n_real {
                continue;
            }
            if !s.boundary[nb as usize] {
                f.cell_chi[nb as usize] = f.cell_chi[c as usize];
                f.processed[nb as usize] = true;
                queue.push(nb);
                continue;
            }
            process_boundary(
                nb,
                &rel,
                &s.boundary,
                &mut f.chi,
                &mut f.cell_chi,
                &mut f.processed,
                &mut queue,
                n_real,
                &range,
            )
            .map_err(|e| d.input_error(e))?;
        }
    }
    Ok(f)
}

/// The [`Relative`] flags of every boundary cell (the expensive part, stars and crossing
/// lookups, in parallel); errors name the internal id.
fn relative_all(d: &Diagram, s: &Surface) -> Result<Vec<Relative>, ClipError> {
    (0..d.n_real)
        .into_par_iter()
        .with_min_len(256)
        .map_init(Star::default, |star, c| {
            if !s.boundary[c as usize] {
                return Ok(Relative::default());
            }
            relative_flags(star, &d.tri, &d.stars, c, s.crossings_of(c))
                .map_err(|_| ClipError::NotClosed { site: c })
        })
        .collect()
}

/// The inside flags of one boundary cell's vertices relative to one of them, computed
/// independently of every other cell (so in parallel): `offs` holds each tetrahedron of the
/// star with the sum of the crossing jumps from the reference to it, and `nbr` one tetrahedron
/// of the star containing each Delaunay neighbour.
#[derive(Clone, Debug, Default)]
struct Relative {
    offs: Vec<(u32, i32)>,
    nbr: Vec<(u32, u32)>,
}

impl Relative {
    /// `offs` is sorted by tetrahedron id.
    fn off(&self, t: u32) -> Option<i32> {
        self.offs
            .binary_search_by_key(&t, |x| x.0)
            .ok()
            .map(|k| self.offs[k].1)
    }
}

/// [`Relative`] of boundary cell `c`; `Err` when two paths around the cell disagree (the
/// surface is not closed).
fn relative_flags(
    star: &mut Star,
    tri: &Triangulation,
    stars: &Adjacency,
    c: u32,
    cr: &[Crossing],
) -> Result<Relative, ()> {
    star.build(tri, stars, c, false);
    let tets = stars.of(c); // sorted
    let local = |t: u32| tets.binary_search(&t).expect("edge ends are in the star") as u32;
    // the jump sums of the edges that have crossings, by edge key (`cr` is sorted by edge)
    let pairs = &mut star.pairs;
    pairs.clear();
    for x in cr {
        let key = (x.j as u64) << 32 | x.k as u64;
        match pairs.last_mut() {
            Some(l) if l.0 == key => l.1 += x.jump as i32,
            _ => pairs.push((key, x.jump as i32)),
        }
    }
    // Built without the canonical order, the star lists the three edges of each tetrahedron
    // together, in the order of `tets`: edges `3a..3a + 3` leave local tetrahedron `a`. Every
    // Voronoi edge is listed once in each direction (in the rings of its two faces), so the
    // edges leaving the tetrahedra reach the whole star: a breadth-first pass sets each offset
    // once and checks every edge once.
    debug_assert_eq!(star.edges.len(), 3 * tets.len());
    const UNSET: i32 = i32::MIN;
    let off = &mut star.off;
    off.clear();
    off.resize(tets.len(), UNSET);
    let order = &mut star.local;
    order.clear();
    if !tets.is_empty() {
        off[0] = 0;
        order.push(0);
    }
    let mut head = 0;
    while head < order.len() {
        let a = order[head] as usize;
        head += 1;
        for &(_, nt, j, k) in &star.edges[3 * a..3 * a + 3] {
            // the jump sum along the edge, in the direction of the face of `j`
            let jumps = if pairs.is_empty() {
                0
            } else {
                let key = (j.min(k) as u64) << 32 | j.max(k) as u64;
                let s = pairs.iter().find(|p| p.0 == key).map_or(0, |p| p.1);
                if j < k {
                    s
                } else {
                    -s
                }
            };
            let b = local(nt) as usize;
            let want = off[a] + jumps;
            if off[b] == UNSET {
                off[b] = want;
                order.push(b as u32);
            } else if off[b] != want {
                return Err(());
            }
        }
    }
    if order.len() != tets.len() {
        return Err(());
    }
    let mut rel = Relative {
        offs: tets.iter().copied().zip(off.iter().copied()).collect(),
        nbr: Vec::with_capacity(20),
    };
    // one tetrahedron of the star for each neighbour (first seen), by a stamp per site
    let seen = &mut star.seen;
    if seen.len() < tri.num_points() {
        seen.resize(tri.num_points(), 0);
    }
    for &(t, _, j, _) in &star.edges {
        if seen[j as usize] != c + 1 {
            seen[j as usize] = c + 1;
            rel.nbr.push((j, t));
        }
    }
    Ok(rel)
}

/// Processes boundary cell `b` from its precomputed relative flags: the absolute flags come
/// from one vertex shared with a processed cell (or with a settled neighbour that meets no
/// triangle); then its unprocessed neighbours are settled (those that meet no triangle, from a
/// shared vertex) or processed the same way, depth first.
#[allow(clippy::too_many_arguments)]
fn process_boundary(
    b: u32,
    rel: &[Relative],
    boundary: &[bool],
    chi: &mut [i8],
    cell_chi: &mut [i8],
    processed: &mut [bool],
    queue: &mut Vec<u32>,
    n_real: u32,
    range: &RangeInclusive<i32>,
) -> Result<(), ClipError> {
    let mut stack = vec![b];
    processed[b as usize] = true;
    while let Some(c) = stack.pop() {
        let r = &rel[c as usize];
        let err = || ClipError::NotClosed { site: c };
        let settled = |j: u32, processed: &[bool]| {
            processed[j as usize] && (j >= n_real || !boundary[j as usize])
        };
        // the base: a vertex whose flag is known
        let mut base = None;
        for &(t, off) in &r.offs {
            if chi[t as usize] != UNSET {
                base = Some(chi[t as usize] as i32 - off);
                break;
            }
        }
        if base.is_none() {
            for &(j, t) in &r.nbr {
                if settled(j, processed) && cell_chi[j as usize] != UNSET {
                    base = Some(cell_chi[j as usize] as i32 - r.off(t).ok_or_else(err)?);
                    break;
                }
            }
        }
        let base = base.ok_or_else(err)?;
        for &(t, off) in &r.offs {
            let v = base + off;
            if !range.contains(&v) {
                return Err(err());
            }
            let y = &mut chi[t as usize];
            if *y != UNSET && *y as i32 != v {
                return Err(err());
            }
            *y = v as i8;
        }
        queue.push(c);
        for &(j, t) in &r.nbr {
            if settled(j, processed) {
                if cell_chi[j as usize] != UNSET && cell_chi[j as usize] != chi[t as usize] {
                    return Err(err());
                }
                continue;
            }
            if processed[j as usize] || j >= n_real {
                continue;
            }
            processed[j as usize] = true;
            if boundary[j as usize] {
                stack.push(j);
            } else {
                cell_chi[j as usize] = chi[t as usize];
                queue.push(j);
            }
        }
    }
    Ok(())
}
