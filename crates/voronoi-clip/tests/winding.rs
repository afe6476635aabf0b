//! [`ClipOptions::winding`]: a closed surface that intersects itself is clipped with its
//! winding number as the multiplicity of the volume. The moments are linear in the surface, so
//! the cells of two overlapping closed meshes taken as one are, cell by cell, the sums of the
//! cells of each alone (the same sites): an exact property that needs no reference solution.
use geometry::TriMesh;
use glam::DVec3;
use proptest::prelude::*;
use voronoi_clip::{clip, ClipError, ClipOptions, Clipped};

fn opts(winding: bool, meshes: bool) -> ClipOptions {
    ClipOptions {
        threads: 1,
        meshes,
        winding,
    }
}

/// `a` and `b` as one mesh (`b` reversed when `flip`: an inside-out part, winding -1).
fn union(a: &TriMesh, b: &TriMesh, flip: bool) -> TriMesh {
    if flip {
        TriMesh::concat(&[a, &b.flipped()])
    } else {
        TriMesh::concat(&[a, b])
    }
}

/// Cell by cell, the clip of `a ∪ b` (winding) against the sum of the clips of `a` and of `b`
/// (`b` reversed when `flip`), volumes and first moments to `tol` of the total.
fn check_additive(a: &TriMesh, b: &TriMesh, flip: bool, sites: &[DVec3]) -> Result<(), String> {
    let both = clip(&union(a, b, flip), sites, &opts(true, false)).map_err(|e| e.to_string())?;
    let ca = clip(a, sites, &opts(false, false)).map_err(|e| e.to_string())?;
    let b = if flip { b.flipped() } else { b.clone() };
    let cb = clip(&b, sites, &opts(true, false)).map_err(|e| e.to_string())?;
    let scale = a.volume().abs() + b.volume().abs();
    let tol = 1e-10 * scale;
    for ((u, x), y) in both.cells.iter().zip(&ca.cells).zip(&cb.cells) {
        let dv = u.volume - (x.volume + y.volume);
        let first = |c: &voronoi_clip::Cell| c.centroid * c.volume;
        let dm = (first(u) - first(x) - first(y)).length();
        if dv.abs() > tol || dm > tol * 10.0 {
            return Err(format!(
                "cell {}: {} against {} + {} (first moments off by {dm:e})",
                u.site, u.volume, x.volume, y.volume
            ));
        }
    }
    let total: f64 = both.cells.iter().map(|c| c.volume).sum();
    let signed = union(a, &b, false).volume();
    if (total - signed).abs() > tol {
        return Err(format!(
            "cells sum to {total}, the signed volume is {signed}"
        ));
    }
    Ok(())
}

fn grid_sites(step: f64, lo: DVec3, hi: DVec3) -> Vec<DVec3> {
    let mut s = Vec::new();
    let n = ((hi - lo) / step).round().as_ivec3();
    for i in 0..=n.x {
        for j in 0..=n.y {
            for k in 0..=n.z {
                s.push(lo + DVec3::new(i as f64, j as f64, k as f64) * step);
            }
        }
    }
    s
}

/// Two unit cubes overlapping by half, with coplanar overlapping faces (the degenerate case of
/// a skinned limb folded flat), sites on a lattice through their faces and edges.
#[test]
fn overlapping_cubes_on_a_lattice_add_up() {
    let a = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let b = TriMesh::cube(DVec3::new(0.5, 0.0, 0.0), DVec3::new(1.5, 1.0, 1.0));
    let sites = grid_sites(0.25, DVec3::splat(-0.25), DVec3::new(1.75, 1.25, 1.25));
    check_additive(&a, &b, false, &sites).unwrap();
    check_additive(&a, &b, true, &sites).unwrap();
    let both = clip(&union(&a, &b, false), &sites, &opts(true, false)).unwrap();
    let v: f64 = both.cells.iter().map(|c| c.volume).sum();
    assert!((v - 2.0).abs() < 1e-12, "{v}");
}

/// Without the option the same surface is refused, naming a cell (it is not the boundary of
/// a volume counted once).
#[test]
fn without_winding_an_overlap_is_refused() {
    let a = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let b = TriMesh::cube(DVec3::new(0.5, 0.2, 0.3), DVec3::new(1.5, 0.7, 0.6));
    let sites = grid_sites(0.3, DVec3::splat(0.05), DVec3::splat(1.25));
    let r = clip(&union(&a, &b, false), &sites, &opts(false, false));
    assert!(matches!(r, Err(ClipError::NotClosed { .. })), "{r:?}");
    assert!(clip(&union(&a, &b, false), &sites, &opts(true, false)).is_ok());
}

/// On a surface that does not intersect itself the option changes nothing, bit for bit, also
/// the cell meshes.
#[test]
fn winding_is_the_identity_on_an_embedded_surface() {
    let a = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let b = TriMesh::cube(DVec3::splat(0.25), DVec3::splat(0.75));
    let hollow = union(&a, &b, true);
    let sites = grid_sites(0.2, DVec3::splat(-0.1), DVec3::splat(1.1));
    let plain: Clipped = clip(&hollow, &sites, &opts(false, true)).unwrap();
    let wound: Clipped = clip(&hollow, &sites, &opts(true, true)).unwrap();
    // bit for bit (Debug prints every digit; `==` fails on the NaN G of empty cells)
    assert_eq!(format!("{:?}", plain.cells), format!("{:?}", wound.cells));
    assert_eq!(plain.meshes.len(), wound.meshes.len());
    for (p, w) in plain.meshes.iter().zip(&wound.meshes) {
        assert_eq!(p.triangles, w.triangles);
        assert_eq!(p.vertices, w.vertices);
    }
}

/// With meshes, every piece of every triangle is kept once: the surface triangles of all cells
/// cover the whole surface, the parts inside the overlap included.
#[test]
fn overlapping_meshes_keep_every_surface_piece() {
    let a = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let b = TriMesh::cube(DVec3::new(0.5, 0.2, 0.3), DVec3::new(1.5, 0.7, 0.6));
    let m = union(&a, &b, false);
    let sites = grid_sites(0.3, DVec3::splat(0.05), DVec3::splat(1.25));
    let c = clip(&m, &sites, &opts(true, true)).unwrap();
    let mut area = 0.0;
    for cm in &c.meshes {
        for (t, s) in cm.triangles.iter().zip(&cm.support) {
            if *s == voronoi_clip::ON_SURFACE {
                let [p, q, r] = t.map(|v| cm.vertices[v as usize]);
                area += 0.5 * (q - p).cross(r - p).length();
            }
        }
    }
    assert!(
        (area - m.area()).abs() < 1e-10 * m.area(),
        "{area} vs {}",
        m.area()
    );
}

fn pt() -> impl Strategy<Value = DVec3> {
    (-1.0..1.5f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// An ellipsoid-like closed mesh (latitude-longitude) of radii `r` about `c`.
fn blob(c: DVec3, r: DVec3) -> TriMesh {
    let (nu, nv) = (6usize, 9usize);
    let mut v = vec![c + DVec3::Z * r.z];
    for i in 1..nu {
        let th = std::f64::consts::PI * i as f64 / nu as f64;
        for j in 0..nv {
            let ph = 2.0 * std::f64::consts::PI * j as f64 / nv as f64;
            v.push(c + DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()) * r);
        }
    }
    v.push(c - DVec3::Z * r.z);
    let south = v.len() as u32 - 1;
    let id = |i: usize, j: usize| (1 + (i - 1) * nv + j % nv) as u32;
    let mut t = Vec::new();
    for j in 0..nv {
        t.push([0, id(1, j), id(1, j + 1)]);
        t.push([south, id(nu - 1, j + 1), id(nu - 1, j)]);
    }
    for i in 1..nu - 1 {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i, j + 1), id(i + 1, j), id(i + 1, j + 1));
            t.push([a, c, b]);
            t.push([b, c, d]);
        }
    }
    TriMesh::new(v, t).expect("blob")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn overlapping_blobs_add_up(
        offset in (0.0..1.2f64, -0.3..0.3f64, -0.3..0.3f64),
        radii in (0.3..0.9f64, 0.3..0.9f64, 0.3..0.9f64),
        flip in any::<bool>(),
        sites in prop::collection::vec(pt(), 4..100),
    ) {
        let a = blob(DVec3::ZERO, DVec3::new(0.8, 0.6, 0.7));
        let b = blob(DVec3::new(offset.0, offset.1, offset.2), DVec3::new(radii.0, radii.1, radii.2));
        let r = check_additive(&a, &b, flip, &sites);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }
}
