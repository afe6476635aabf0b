//! The warm start (`Triangulation::update`) against fresh builds: random moves, moves with the
//! vertices renamed, moves onto and off an exactly co-spherical grid. The result must have the
//! tetrahedra of a fresh build of the moved points, whatever path (kept, repaired by flips,
//! rebuilt) it took, and pass the exhaustive validation.

use delaunay3::{BuildOptions, Triangulation, Update};
use glam::DVec3;

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn vec(&mut self) -> DVec3 {
        DVec3::new(self.next(), self.next(), self.next())
    }
}

/// Eight far points that fix the hull (as the clipper's ghost sites do).
fn frame() -> Vec<DVec3> {
    (0..8)
        .map(|g| {
            DVec3::new(
                if g & 1 == 0 { -8.0 } else { 9.0 },
                if g & 2 == 0 { -8.0 } else { 9.0 },
                if g & 4 == 0 { -8.0 } else { 9.0 },
            )
        })
        .collect()
}

/// The tetrahedra as sorted vertex sets, sorted.
fn canonical(t: &Triangulation) -> Vec<[u32; 4]> {
    let mut v: Vec<[u32; 4]> = (0..t.num_tets() as u32)
        .map(|i| {
            let mut x = t.tet(i);
            x.sort_unstable();
            x
        })
        .collect();
    v.sort_unstable();
    v
}

fn opts() -> BuildOptions {
    BuildOptions {
        threads: 1,
        seed: 0,
    }
}

/// Updates `t` to `pts` (renamed by `relabel`) and checks it against a fresh build.
fn check(t: &mut Triangulation, pts: &[DVec3], relabel: &[u32]) -> Update {
    let how = t.update(pts, relabel).expect("update");
    t.validate().expect("valid after update");
    let fresh = Triangulation::from_slice(pts, &opts()).expect("build");
    assert_eq!(
        canonical(t),
        canonical(&fresh),
        "update ({how:?}) differs from a build"
    );
    assert_eq!(t.points(), pts);
    how
}

fn identity(n: usize) -> Vec<u32> {
    (0..n as u32).collect()
}

#[test]
fn random_moves_equal_fresh_builds_and_are_repaired() {
    let mut rng = Rng(7);
    let mut pts: Vec<DVec3> = (0..1500).map(|_| rng.vec()).collect();
    pts.extend(frame());
    let mut t = Triangulation::from_slice(&pts, &opts()).unwrap();
    let mut seen = [0usize; 3];
    for round in 0..30 {
        // from a tenth of the spacing down to a thousandth
        let step = 0.01 * 0.85f64.powi(round);
        for p in pts.iter_mut().take(1500) {
            *p += (rng.vec() - 0.5) * step;
        }
        let how = check(&mut t, &pts, &identity(pts.len()));
        seen[how as usize] += 1;
    }
    // kept as it was, repaired by flips, rebuilt: the warm paths must be taken
    assert!(seen[1] > 0, "no update was repaired: {seen:?}");
}

#[test]
fn renamed_vertices_equal_fresh_builds() {
    let mut rng = Rng(11);
    let mut pts: Vec<DVec3> = (0..600).map(|_| rng.vec()).collect();
    pts.extend(frame());
    let mut t = Triangulation::from_slice(&pts, &opts()).unwrap();
    for _ in 0..6 {
        // swap pairs of points: vertex v becomes vertex relabel[v]
        let n = pts.len() - 8;
        let mut relabel = identity(pts.len());
        for k in (0..n - 1).step_by(7) {
            relabel.swap(k, k + 1);
        }
        let mut moved = pts.clone();
        for v in 0..pts.len() {
            moved[relabel[v] as usize] = pts[v];
        }
        for p in moved.iter_mut().take(n) {
            *p += (rng.vec() - 0.5) * 1e-3;
        }
        check(&mut t, &moved, &relabel);
        pts = moved;
    }
}

/// A grid whose axes have random (non-lattice) coordinates: every grid cell's eight corners
/// are exactly co-spherical, so the perturbation decides.
fn irregular_grid(rng: &mut Rng, k: usize) -> Vec<DVec3> {
    let axis = |rng: &mut Rng| {
        let mut a: Vec<f64> = (0..k)
            .map(|i| (i as f64 + 0.2 + 0.6 * rng.next()) / k as f64)
            .collect();
        a.sort_by(f64::total_cmp);
        a
    };
    let (xs, ys, zs) = (axis(rng), axis(rng), axis(rng));
    let mut out = Vec::new();
    for &x in &xs {
        for &y in &ys {
            for &z in &zs {
                out.push(DVec3::new(x, y, z));
            }
        }
    }
    out
}

#[test]
fn moves_onto_and_off_cospherical_sets_equal_fresh_builds() {
    let mut rng = Rng(3);
    let mut grid = irregular_grid(&mut rng, 8);
    let n = grid.len();
    grid.extend(frame());
    let jittered: Vec<DVec3> = grid
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            if i < n {
                p + (rng.vec() - 0.5) * 1e-3
            } else {
                p
            }
        })
        .collect();
    let mut t = Triangulation::from_slice(&jittered, &opts()).unwrap();
    let id = identity(grid.len());
    // onto the grid (co-spherical sets appear), off again, and half of the points only
    check(&mut t, &grid, &id);
    check(&mut t, &jittered, &id);
    let half: Vec<DVec3> = (0..grid.len())
        .map(|i| if i % 2 == 0 { grid[i] } else { jittered[i] })
        .collect();
    check(&mut t, &half, &id);
    check(&mut t, &grid, &id);
}

#[test]
fn changed_counts_and_bad_relabels_rebuild() {
    let mut rng = Rng(5);
    let mut pts: Vec<DVec3> = (0..200).map(|_| rng.vec()).collect();
    let mut t = Triangulation::from_slice(&pts, &opts()).unwrap();
    // not a permutation
    let mut bad = identity(pts.len());
    bad[3] = 4;
    assert_eq!(check(&mut t, &pts, &bad), Update::Rebuilt);
    pts.push(rng.vec());
    assert_eq!(check(&mut t, &pts, &identity(pts.len())), Update::Rebuilt);
    // unchanged points: kept as they are
    assert_eq!(check(&mut t, &pts, &identity(pts.len())), Update::Kept);
}
