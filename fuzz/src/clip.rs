//! The clip target: `voronoi_clip::clip3::clip_mesh` on a small valid mesh (tetrahedron, cube,
//! octahedron, L-shaped prism; scaled and moved) with sites decoded from the bytes, drawn at
//! and near the mesh's vertices, edges and faces: exactly on them, duplicated, a few ulps
//! apart, just outside, on a lattice.
//!
//! The oracle: the clip succeeds; no cell has a NaN volume or centroid; every volume is
//! `>= -1e-12 V`; the volumes sum to the mesh volume `V` within `1e-9 V`; every non-empty
//! cell's triangulated boundary is closed and consistently oriented and encloses the cell's
//! volume (within `1e-9 V`). With [`ClipOptions::winding`]: the mesh and a copy moved by half
//! its box in `x` and a quarter in `y` (faces coplanar in `z`), clipped as one self-intersecting
//! surface, give cell by cell the sum of the two clips (volumes and first moments within
//! `1e-9 V`). The warm start: the sites moved (kept, a few ulps, or to another feature point)
//! and clipped from the first clip's [`WarmStart`] give the fresh clip's cells bit for bit.

use crate::{Target, Verdict};
use glam::DVec3;
use voronoi_clip::clip3::{clip_mesh, clip_mesh_warm, ClipOptions, WarmStart};
use voronoi_clip::mesh::TriMesh;

/// Sites per execution at most.
const MAX_SITES: usize = 24;

/// Reads bytes in order; zeros once they run out (every input decodes to a case).
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }

    /// A fraction in `[0, 1]` with the special values 0, 1/2, 1/3, 1 likely.
    fn unit(&mut self) -> f64 {
        match self.u8() {
            0 => 0.0,
            1 => 1.0,
            2 => 0.5,
            3 => 1.0 / 3.0,
            b => {
                let lo = self.u8() as f64;
                (b as f64 * 256.0 + lo) / 65535.0
            }
        }
    }

    /// A signed step of ulps in `-8..=7`.
    fn ulps(&mut self) -> i64 {
        (self.u8() % 16) as i64 - 8
    }
}

/// `x` (finite, normal) moved by `k` ulps towards `+inf` (`k > 0`) or `-inf`.
fn ulp_step(x: f64, k: i64) -> f64 {
    let bits = x.to_bits() as i64;
    let moved = if x > 0.0 { bits + k } else { bits - k };
    f64::from_bits(moved as u64)
}

/// The tetrahedron, cube, octahedron and L-shaped prism, all outward.
fn base_mesh(which: u8) -> TriMesh {
    let v = DVec3::new;
    match which % 4 {
        0 => TriMesh {
            vertices: vec![v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.), v(0., 0., 1.)],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        },
        1 => TriMesh::cube(DVec3::ZERO, DVec3::ONE),
        2 => {
            let vertices = vec![
                v(1., 0., 0.),
                v(-1., 0., 0.),
                v(0., 1., 0.),
                v(0., -1., 0.),
                v(0., 0., 1.),
                v(0., 0., -1.),
            ];
            let mut triangles = Vec::new();
            for (a, b) in [(0, 2), (2, 1), (1, 3), (3, 0)] {
                triangles.push([a, b, 4]);
                triangles.push([b, a, 5]);
            }
            TriMesh {
                vertices,
                triangles,
            }
        }
        _ => TriMesh::l_shape(),
    }
}

/// The mesh of the case: a base mesh, scaled by a power of two or of ten, and moved.
fn mesh(b: &mut Bytes<'_>) -> TriMesh {
    let mut m = base_mesh(b.u8());
    let scale = [1.0, 1e-3, 1e3, 0.1, 7.0, 1.0, 1.0, 2f64.powi(-20)][(b.u8() % 8) as usize];
    let shift = [0.0, 1.0, -0.5, 1e3, 0.1, 0.0, 0.0, 0.0][(b.u8() % 8) as usize];
    // Moved by a multiple of the size, so that the coordinates resolve the mesh to ~1e-13.
    for p in &mut m.vertices {
        *p = (*p + DVec3::splat(shift)) * scale;
    }
    m
}

/// One site near the mesh's features or the sites so far.
fn site(b: &mut Bytes<'_>, m: &TriMesh, sites: &[DVec3]) -> DVec3 {
    let vs = &m.vertices;
    let tri = |b: &mut Bytes<'_>| m.triangles[b.u8() as usize % m.triangles.len()];
    let (lo, hi) = m.bbox();
    let kind = b.u8();
    let p = match kind % 10 {
        0 => vs[b.u8() as usize % vs.len()],
        1 | 2 => {
            let t = tri(b);
            let e = b.u8() as usize % 3;
            let s = b.unit();
            vs[t[e] as usize].lerp(vs[t[(e + 1) % 3] as usize], s)
        }
        3 => {
            let t = tri(b);
            let (u, w) = (b.unit(), b.unit());
            let (u, w) = if u + w > 1.0 {
                (1.0 - u, 1.0 - w)
            } else {
                (u, w)
            };
            let [a, c, d] = t.map(|i| vs[i as usize]);
            a + (c - a) * u + (d - a) * w
        }
        4 => {
            let (x, y, z) = (b.unit(), b.unit(), b.unit());
            lo + (hi - lo) * DVec3::new(x, y, z)
        }
        5 | 6 if !sites.is_empty() => sites[b.u8() as usize % sites.len()],
        7 => {
            let n = 1u32 << (b.u8() % 4 + 1);
            let q = |b: &mut Bytes<'_>| (b.u8() as u32 % (n + 1)) as f64 / n as f64;
            let (x, y, z) = (q(b), q(b), q(b));
            lo + (hi - lo) * DVec3::new(x, y, z)
        }
        8 => {
            // Just outside or inside: a vertex pushed along a direction by a tiny amount.
            let c = vs[b.u8() as usize % vs.len()];
            let d = DVec3::new(b.u8() as f64 - 128.0, b.u8() as f64 - 128.0, 1.0);
            c + d * (hi - lo).max_element() * 1e-12
        }
        _ => lo + (hi - lo) * 0.5,
    };
    // Duplicates (kind 5) stay exact; otherwise a few ulps on some coordinates (not from 0,
    // where an ulp is a subnormal that the clip refuses as inadmissible).
    if kind % 10 == 5 || kind & 0x80 == 0 {
        return p;
    }
    let mut step = |x: f64| {
        let k = b.ulps();
        if x == 0.0 {
            x
        } else {
            ulp_step(x, k)
        }
    };
    let q = DVec3::new(step(p.x), step(p.y), step(p.z));
    if geom_predicates::check_point3(q).is_ok() {
        q
    } else {
        p
    }
}

/// The case the bytes describe: a mesh and its sites.
pub fn decode(bytes: &[u8]) -> (TriMesh, Vec<DVec3>) {
    let (m, sites, _) = decode_moved(bytes);
    (m, sites)
}

/// [`decode`], and the sites moved for the warm start's oracle (the remaining bytes): each
/// kept, moved a few ulps, or replaced by another feature point.
fn decode_moved(bytes: &[u8]) -> (TriMesh, Vec<DVec3>, Vec<DVec3>) {
    let mut b = Bytes(bytes);
    let m = mesh(&mut b);
    let n = 1 + b.u8() as usize % MAX_SITES;
    let mut sites = Vec::with_capacity(n);
    for _ in 0..n {
        let p = site(&mut b, &m, &sites);
        sites.push(p);
    }
    let mut moved = sites.clone();
    for i in 0..n {
        moved[i] = match b.u8() % 4 {
            0 => moved[i],
            1 => {
                let p = moved[i];
                let k = b.ulps();
                let q = DVec3::new(ulp_step(p.x, k), p.y, p.z);
                if p.x != 0.0 && geom_predicates::check_point3(q).is_ok() {
                    q
                } else {
                    p
                }
            }
            _ => site(&mut b, &m, &moved),
        };
    }
    (m, sites, moved)
}

/// One execution: clip and check the oracle.
fn run(bytes: &[u8]) -> Verdict {
    let (m, sites, moved) = decode_moved(bytes);
    let opts = ClipOptions {
        threads: 1,
        meshes: true,
        winding: false,
    };
    match clip_mesh(&m.vertices, &m.triangles, &sites, &opts) {
        Err(e) => Verdict::Fail(format!("clip_mesh failed: {e}")),
        Ok(c) => match check(&m, &c).and_then(|class| {
            check_winding(&m, &sites, &c)?;
            check_warm(&m, &sites, &moved, &c)?;
            Ok(class)
        }) {
            Ok(class) => Verdict::Pass(class),
            Err(why) => Verdict::Fail(why),
        },
    }
}

/// The warm start's oracle: clipping `sites` and then `moved` with one [`WarmStart`] gives, bit
/// for bit, the cells of fresh clips (`c` is the fresh clip of `sites`).
fn check_warm(
    m: &TriMesh,
    sites: &[DVec3],
    moved: &[DVec3],
    c: &voronoi_clip::clip3::Clipped,
) -> Result<(), String> {
    let opts = ClipOptions {
        threads: 1,
        meshes: false,
        winding: false,
    };
    let mut warm = WarmStart::default();
    let clip = |s: &[DVec3], w: Option<&mut WarmStart>| {
        match w {
            Some(w) => clip_mesh_warm(&m.vertices, &m.triangles, s, &opts, w),
            None => clip_mesh(&m.vertices, &m.triangles, s, &opts),
        }
        .map_err(|e| format!("warm oracle: clip failed: {e}"))
    };
    let first = clip(sites, Some(&mut warm))?;
    if format!("{:?}", first.cells) != format!("{:?}", c.cells) {
        return Err("warm oracle: the first warm clip differs from the fresh one".into());
    }
    let again = clip(moved, Some(&mut warm))?;
    let fresh = clip(moved, None)?;
    match (0..fresh.cells.len())
        .find(|&i| format!("{:?}", again.cells[i]) != format!("{:?}", fresh.cells[i]))
    {
        Some(i) => Err(format!(
            "warm oracle: after the move, cell {i} differs from a fresh clip (kept {})",
            again.stats.kept_triangulation
        )),
        None => Ok(()),
    }
}

/// The winding oracle: `m` and its copy moved by `(0.5, 0.25, 0)` of its box, clipped as one
/// surface with [`ClipOptions::winding`], against the clip `c` of `m` plus the clip of the copy.
fn check_winding(
    m: &TriMesh,
    sites: &[DVec3],
    c: &voronoi_clip::clip3::Clipped,
) -> Result<(), String> {
    let (lo, hi) = m.bbox();
    let d = (hi - lo) * DVec3::new(0.5, 0.25, 0.0);
    let moved = TriMesh {
        vertices: m.vertices.iter().map(|&p| p + d).collect(),
        triangles: m.triangles.clone(),
    };
    if moved
        .vertices
        .iter()
        .any(|&p| geom_predicates::check_point3(p).is_err())
    {
        return Ok(()); // the copy leaves the admissible range: nothing to compare
    }
    let union = TriMesh::concat(&[m, &moved]);
    let opts = |winding| ClipOptions {
        threads: 1,
        meshes: false,
        winding,
    };
    let both = clip_mesh(&union.vertices, &union.triangles, sites, &opts(true))
        .map_err(|e| format!("winding clip of the mesh and its copy failed: {e}"))?;
    let copy = clip_mesh(&moved.vertices, &moved.triangles, sites, &opts(false))
        .map_err(|e| format!("clip of the moved copy failed: {e}"))?;
    let tol = 2e-9 * m.volume();
    let first = |x: &voronoi_clip::Cell| x.centroid * x.volume;
    for (i, ((u, a), b)) in both.cells.iter().zip(&c.cells).zip(&copy.cells).enumerate() {
        let dv = u.volume - (a.volume + b.volume);
        let dm = (first(u) - first(a) - first(b)).length();
        let reach = 1.0 + u.centroid.abs().max_element();
        if !(dv.abs() <= tol && dm <= tol * reach) {
            return Err(format!(
                "winding: cell {i} of the mesh and its copy holds {} with first moment off by \
                 {dm:e}; the two clips hold {} + {}",
                u.volume, a.volume, b.volume
            ));
        }
    }
    Ok(())
}

/// The oracle; `Ok` carries a coarse class of the case (cells, boundary cells, duplicates).
pub fn check(m: &TriMesh, c: &voronoi_clip::clip3::Clipped) -> Result<String, String> {
    let v = m.volume();
    let mut sum = 0.0;
    for (i, cell) in c.cells.iter().enumerate() {
        if cell.volume.is_nan() || cell.centroid.is_nan() {
            return Err(format!("cell {i}: NaN volume or centroid ({cell:?})"));
        }
        if cell.volume < -1e-12 * v {
            return Err(format!("cell {i}: negative volume {}", cell.volume));
        }
        sum += cell.volume;
        if let Some(cm) = c.meshes.get(i).filter(|cm| !cm.triangles.is_empty()) {
            if let Err(e) = cm.check_closed() {
                return Err(format!(
                    "cell {i}: boundary not closed at the directed edge {e:?}"
                ));
            }
            // The boundary's vertices are rounded: allow for moving each by an ulp of the
            // largest coordinate over the cell's area.
            let big = cm
                .vertices
                .iter()
                .fold(0.0f64, |a, p| a.max(p.abs().max_element()));
            let area: f64 = cm
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|k| cm.vertices[k as usize]);
                    (b - a).cross(c - a).length() / 2.0
                })
                .sum();
            let mv = cm.volume();
            if (mv - cell.volume).abs() > 1e-9 * v + 8.0 * f64::EPSILON * big * area {
                return Err(format!(
                    "cell {i}: boundary encloses {mv}, the cell's volume is {}",
                    cell.volume
                ));
            }
        }
    }
    if (sum - v).abs() > 1e-9 * v {
        return Err(format!(
            "cell volumes sum to {sum}, the mesh's volume is {v} (relative error {:.3e})",
            (sum - v).abs() / v
        ));
    }
    let bnd = c.stats.boundary_cells.min(4);
    let dup = c.stats.duplicate_sites.min(2);
    Ok(format!(
        "cells {} boundary {bnd} duplicates {dup}",
        c.cells.len().min(8)
    ))
}

/// The case as text: the mesh (vertices, triangles, volume) and the sites, shortest
/// round-trip digits, then the oracle's verdict.
fn describe(bytes: &[u8]) -> String {
    use std::fmt::Write as _;
    let (m, sites) = decode(bytes);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "mesh: {} vertices, volume {:?}",
        m.vertices.len(),
        m.volume()
    );
    for p in &m.vertices {
        let _ = writeln!(s, "v {:?} {:?} {:?}", p.x, p.y, p.z);
    }
    for t in &m.triangles {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let _ = writeln!(s, "sites: {}", sites.len());
    for p in &sites {
        let _ = writeln!(s, "{:?} {:?} {:?}", p.x, p.y, p.z);
    }
    let _ = writeln!(s, "verdict: {:?}", run(bytes));
    s
}

/// The clip target.
pub fn target() -> Target {
    Target {
        name: "clip",
        about: "voronoi_clip::clip3::clip_mesh on small meshes, sites near their features; oracle: sum, NaN, sign, closed cells, winding additivity, warm start equals fresh",
        run,
        dict: &[],
        describe: Some(describe),
    }
}
