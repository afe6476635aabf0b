//! Compares with scikit-image's `marching_cubes(method="lewiner")` when python3 with
//! scikit-image is available (skipped with a note otherwise).

use marching_cubes::{marching_cubes, sdf, Grid};
use regularity::rng::SplitMix64;
use std::process::Command;

const PY: &str = r#"
import sys, numpy as np
from skimage.measure import marching_cubes
d = sys.argv[1]
for line in open(d + "/list.txt"):
    name, nx, ny, nz = line.split()
    nx, ny, nz = int(nx), int(ny), int(nz)
    vol = np.fromfile(f"{d}/{name}.f32", dtype=np.float32).reshape(nz, ny, nx)
    v, f, _, _ = marching_cubes(vol, level=0.0, method="lewiner")
    np.ascontiguousarray(v, dtype=np.float64).tofile(f"{d}/{name}.verts")
    np.ascontiguousarray(f, dtype=np.int64).tofile(f"{d}/{name}.faces")
"#;

fn have_skimage() -> bool {
    Command::new("python3")
        .args(["-c", "import skimage"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

type Tri = [[u32; 3]; 3];

fn canon(mut t: Tri) -> Tri {
    let m = (0..3).min_by_key(|&i| t[i]).unwrap();
    t.rotate_left(m);
    t
}

/// Compares on a grid of f32-representable values (skimage computes in f32 input / f64
/// arithmetic / f32 output; we compute the same doubles, so rounding ours to f32 must give
/// its vertices bit for bit). Returns (triangles, vertices, max |ours - theirs|).
fn write_grid(dir: &std::path::Path, list: &mut String, name: &str, v: &[f64], dims: [usize; 3]) {
    for &x in v {
        assert_eq!(x as f32 as f64, x);
    }
    let bytes: Vec<u8> = v.iter().flat_map(|&x| (x as f32).to_le_bytes()).collect();
    std::fs::write(dir.join(format!("{name}.f32")), bytes).unwrap();
    list.push_str(&format!("{name} {} {} {}\n", dims[0], dims[1], dims[2]));
}

fn compare(dir: &std::path::Path, name: &str, v: &[f64], dims: [usize; 3]) -> (usize, usize, f64) {
    let vb = std::fs::read(dir.join(format!("{name}.verts"))).unwrap();
    let fb = std::fs::read(dir.join(format!("{name}.faces"))).unwrap();
    let sv: Vec<[f64; 3]> = vb
        .chunks_exact(24)
        .map(|c| {
            let f = |k: usize| f64::from_le_bytes(c[8 * k..8 * k + 8].try_into().unwrap());
            // skimage columns (i, j, k) = our (z, y, x)
            [f(2), f(1), f(0)]
        })
        .collect();
    let sf: Vec<[usize; 3]> = fb
        .chunks_exact(24)
        .map(|c| {
            std::array::from_fn(|k| {
                i64::from_le_bytes(c[8 * k..8 * k + 8].try_into().unwrap()) as usize
            })
        })
        .collect();
    let m = marching_cubes(&Grid::new(v, dims), 0.0).unwrap();
    assert_eq!(m.triangles.len(), sf.len(), "triangle count");
    assert_eq!(m.vertices.len(), sv.len(), "vertex count");
    // vertex sets, sorted
    let key = |p: [f64; 3]| p.map(|x| (x as f32).to_bits());
    let mut a: Vec<[u32; 3]> = m.vertices.iter().map(|p| key(p.to_array())).collect();
    let mut b: Vec<[u32; 3]> = sv.iter().map(|&p| key(p)).collect();
    a.sort_unstable();
    b.sort_unstable();
    assert!(a == b, "vertex sets differ");
    // pair vertices by their f32 key (sorted the same way), then measure the f64 gap
    let mut ours: Vec<([u32; 3], [f64; 3])> = m
        .vertices
        .iter()
        .map(|p| (key(p.to_array()), p.to_array()))
        .collect();
    let mut theirs: Vec<([u32; 3], [f64; 3])> = sv.iter().map(|&p| (key(p), p)).collect();
    ours.sort_by_key(|p| p.0);
    theirs.sort_by_key(|p| p.0);
    let dmax = ours
        .iter()
        .zip(&theirs)
        .map(|(p, q)| (0..3).map(|k| (p.1[k] - q.1[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    // triangles as oriented position triples: ours [a, b, c] is skimage's [c, b, a]
    let mut ta: Vec<Tri> = m
        .triangles
        .iter()
        .map(|t| canon(t.map(|i| key(m.vertices[i as usize].to_array()))))
        .collect();
    let mut tb: Vec<Tri> = sf
        .iter()
        .map(|f| canon([key(sv[f[2]]), key(sv[f[1]]), key(sv[f[0]])]))
        .collect();
    ta.sort_unstable();
    tb.sort_unstable();
    assert!(ta == tb, "oriented triangle sets differ");
    (m.triangles.len(), m.vertices.len(), dmax)
}

#[test]
fn matches_scikit_image() {
    if !have_skimage() {
        test_skip::skip_or_fail("skimage", "python3 with scikit-image not available");
        return;
    }
    let dir = std::env::temp_dir().join(format!("mc-skimage-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut grids: Vec<(String, Vec<f64>, [usize; 3])> = Vec::new();
    // SDF grids (f32-rounded), unit spacing
    for (shape, n) in [("sphere", 30), ("torus", 41), ("sphere", 64)] {
        let (v, _, _) = sdf::chapter5_grid(shape, n);
        let v: Vec<f64> = v.iter().map(|&x| x as f32 as f64).collect();
        grids.push((format!("{shape}{n}"), v, [n, n, n]));
    }
    // random grids (ambiguous cases, centre vertices) and quantised ones (face-test ties)
    let mut rng = SplitMix64::new(3);
    for trial in 0..40 {
        let (nx, ny, nz) = (6 + trial % 3, 7, 5 + trial % 4);
        let v: Vec<f64> = (0..nx * ny * nz)
            .map(|_| {
                if trial % 2 == 0 {
                    rng.range(-1.0, 1.0) as f32 as f64
                } else {
                    [-3.0, -1.0, 1.0, 3.0][rng.below(4)]
                }
            })
            .collect();
        grids.push((format!("random{trial}"), v, [nx, ny, nz]));
    }
    // random grids with an outside border and quantised values (ties in the face tests)
    for trial in 0..40 {
        let n = 8;
        let v: Vec<f64> = (0..n * n * n)
            .map(|i| {
                let (x, y, z) = (i % n, (i / n) % n, i / (n * n));
                let r = [-3.0, -1.0, 1.0, 3.0][rng.below(4)];
                if [x, y, z].iter().any(|&c| c == 0 || c == n - 1) {
                    1.0
                } else {
                    r
                }
            })
            .collect();
        grids.push((format!("closed{trial}"), v, [n, n, n]));
    }
    let mut list = String::new();
    for (name, v, dims) in &grids {
        write_grid(&dir, &mut list, name, v, *dims);
    }
    std::fs::write(dir.join("list.txt"), list).unwrap();
    let out = Command::new("python3")
        .args(["-c", PY, dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut nonmanifold = 0;
    for (name, v, dims) in &grids {
        let (t, nv, d) = compare(&dir, name, v, *dims);
        if !name.starts_with("random") && !name.starts_with("closed") {
            println!("{name}: {t} triangles, {nv} vertices identical to skimage's; max |dv| = {d:.1e} (its f32 output)");
        }
        let topo = marching_cubes(&Grid::new(v, *dims), 0.0)
            .unwrap()
            .topology();
        nonmanifold +=
            usize::from(name.starts_with("closed") && !topo.is_closed_oriented_manifold());
    }
    println!("{} random grids: identical oriented triangles and vertices; {nonmanifold} of the 40 quantised closed-border ones have non-manifold edges, in skimage too", grids.len() - 3);
    let _ = std::fs::remove_dir_all(&dir);
}
