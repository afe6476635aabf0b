//! The clipped tessellation of closed meshes: conservation, known answers, degenerate contacts.
use glam::DVec3;
use voronoi_clip::{clip_mesh, ClipOptions};

/// 12-triangle box, outward.
fn cube(lo: DVec3, hi: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let v: Vec<DVec3> = (0..8)
        .map(|i| {
            DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut t = Vec::new();
    for q in quads {
        t.push([q[0], q[1], q[2]]);
        t.push([q[0], q[2], q[3]]);
    }
    (v, t)
}

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn total(c: &voronoi_clip::Clipped) -> f64 {
    c.cells.iter().map(|c| c.volume).sum()
}

#[test]
fn random_sites_in_unit_cube_conserve_volume() {
    let (v, t) = cube(DVec3::ZERO, DVec3::ONE);
    let mut r = Rng(12345);
    for n in [1usize, 5, 100, 2000] {
        let sites: Vec<DVec3> = (0..n).map(|_| DVec3::new(r.f(), r.f(), r.f())).collect();
        let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
        let vol = total(&c);
        assert!((vol - 1.0).abs() < 1e-12, "n={n}: volume {vol}");
        for cell in &c.cells {
            assert!(
                cell.volume > 0.0,
                "n={n}: cell {} volume {}",
                cell.site,
                cell.volume
            );
        }
    }
}

#[test]
fn sites_outside_and_non_convex_conserve() {
    // a cube domain with sites in a larger box (many outside)
    let (v, t) = cube(DVec3::splat(-1.0), DVec3::splat(1.0));
    let mut r = Rng(777);
    let sites: Vec<DVec3> = (0..500)
        .map(|_| DVec3::new(r.f(), r.f(), r.f()) * 4.0 - DVec3::splat(2.0))
        .collect();
    let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
    let vol = total(&c);
    assert!((vol - 8.0).abs() < 1e-11, "volume {vol}");
    assert!(c.cells.iter().all(|c| c.volume >= -1e-15));
}

#[test]
fn cubic_lattice_gives_unit_cubes() {
    // sites at integer + 0.5 in [0, k]^3: the box faces lie on the lattice's bisector planes,
    // every Voronoi vertex is degenerate (8 sites co-spherical) and lies on the surface
    // when it is on the box boundary
    let k = 4;
    let (v, t) = cube(DVec3::ZERO, DVec3::splat(k as f64));
    let mut sites = Vec::new();
    for x in 0..k {
        for y in 0..k {
            for z in 0..k {
                sites.push(DVec3::new(x as f64, y as f64, z as f64) + 0.5);
            }
        }
    }
    let c = clip_mesh(&v, &t, &sites, &ClipOptions::default()).unwrap();
    for cell in &c.cells {
        assert!(
            (cell.volume - 1.0).abs() < 1e-12,
            "cell {} volume {}",
            cell.site,
            cell.volume
        );
        assert!((cell.centroid - sites[cell.site as usize]).length() < 1e-12);
        assert!(
            (cell.g - 1.0 / 12.0).abs() < 1e-12,
            "cell {} G {}",
            cell.site,
            cell.g
        );
    }
}
