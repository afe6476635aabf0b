//! Demo pictures of [`cvt_render::surface`] and [`cvt_render::bars`], written to
//! `target/cvt-render-demo/`:
//!
//! - `sphere.png`: a unit icosphere (5 subdivisions, 20480 triangles) coloured by the z of
//!   each triangle's centroid, from the default three-quarter view;
//! - `sphere_top.png`: the same from above (azimuth 0, elevation 90), a few triangles without
//!   a value (grey);
//! - `sphere_1m.png`: a UV sphere of about a million triangles (timed);
//! - `bars.png`: made-up accuracy rankings of four methods over four criteria, with error bars.
//!
//! `cargo run --release -p cvt-render --example surface_demo`

use cvt_render::bars::{render_bars, BarPlot, HEIGHT, WIDTH};
use cvt_render::save_png;
use cvt_render::surface::{render_surface, SurfacePlot, View};
use glam::DVec3;
use std::collections::HashMap;
use std::path::Path;
use std::time::Instant;

/// The unit icosphere after `levels` subdivisions (outward triangles).
fn icosphere(levels: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let p = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<DVec3> = [
        (-1.0, p, 0.0),
        (1.0, p, 0.0),
        (-1.0, -p, 0.0),
        (1.0, -p, 0.0),
        (0.0, -1.0, p),
        (0.0, 1.0, p),
        (0.0, -1.0, -p),
        (0.0, 1.0, -p),
        (p, 0.0, -1.0),
        (p, 0.0, 1.0),
        (-p, 0.0, -1.0),
        (-p, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut t: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut half = |a: u32, b: u32, v: &mut Vec<DVec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push((v[a as usize] + v[b as usize]).normalize());
                v.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(4 * t.len());
        for [a, b, c] in t {
            let (ab, bc, ca) = (half(a, b, &mut v), half(b, c, &mut v), half(c, a, &mut v));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        t = next;
    }
    (v, t)
}

/// A unit UV sphere with `n` rings and `m` segments (`2 n m` triangles, some degenerate at
/// the poles).
fn uv_sphere(n: u32, m: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut v = Vec::with_capacity(((n + 1) * m) as usize);
    for i in 0..=n {
        let th = std::f64::consts::PI * f64::from(i) / f64::from(n);
        for j in 0..m {
            let ph = std::f64::consts::TAU * f64::from(j) / f64::from(m);
            v.push(DVec3::new(
                th.sin() * ph.cos(),
                th.sin() * ph.sin(),
                th.cos(),
            ));
        }
    }
    let mut t = Vec::with_capacity((2 * n * m) as usize);
    for i in 0..n {
        for j in 0..m {
            let (a, b) = (i * m + j, i * m + (j + 1) % m);
            t.push([a, a + m, b + m]);
            t.push([a, b + m, b]);
        }
    }
    (v, t)
}

/// The z of each triangle's centroid.
fn centroid_z(v: &[DVec3], t: &[[u32; 3]]) -> Vec<f64> {
    t.iter()
        .map(|tri| tri.iter().map(|&i| v[i as usize].z).sum::<f64>() / 3.0)
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new("target/cvt-render-demo");

    let (v, t) = icosphere(5);
    let values = centroid_z(&v, &t);
    let plot = SurfacePlot {
        vertices: &v,
        triangles: &t,
        values: &values,
        range: (-1.0, 1.0),
        label: "z of the triangle's centroid",
        title: "unit icosphere coloured by z",
        view: View::default(),
    };
    let (rgb, w, h) = render_surface(&plot)?;
    save_png(&dir.join("sphere.png"), &rgb, w, h)?;

    let mut gappy = values.clone();
    for k in (0..gappy.len()).step_by(7) {
        gappy[k] = f64::NAN;
    }
    let top = SurfacePlot {
        values: &gappy,
        range: (-0.5, 0.5),
        title: "from above, every 7th triangle without a value",
        view: View {
            azimuth: 0.0,
            elevation: 90.0,
        },
        ..plot
    };
    let (rgb, w, h) = render_surface(&top)?;
    save_png(&dir.join("sphere_top.png"), &rgb, w, h)?;

    let (v, t) = uv_sphere(500, 1000);
    let values = centroid_z(&v, &t);
    let big = SurfacePlot {
        vertices: &v,
        triangles: &t,
        values: &values,
        title: "UV sphere, 1M triangles",
        ..plot
    };
    let start = Instant::now();
    let (rgb, w, h) = render_surface(&big)?;
    println!(
        "{} triangles rendered in {:.3} s",
        t.len(),
        start.elapsed().as_secs_f64()
    );
    save_png(&dir.join("sphere_1m.png"), &rgb, w, h)?;

    let groups = ["Dmean", "Drmse", "Nmean", "Nrmse"];
    let ranks: [[f64; 4]; 4] = [
        [1.4, 1.6, 1.9, 2.1],
        [2.2, 2.0, 1.7, 1.6],
        [2.9, 3.1, 2.8, 2.7],
        [3.5, 3.3, 3.6, 3.6],
    ];
    let stds: [[f64; 4]; 4] = [
        [0.6, 0.7, 0.8, 0.9],
        [0.8, 0.7, 0.9, 0.8],
        [0.9, 0.8, 0.7, 0.8],
        [0.6, 0.8, 0.5, 0.6],
    ];
    let names = ["VCVT", "RVD", "marching cubes", "isotropic remesh"];
    let series: Vec<(&str, &[f64])> = names
        .iter()
        .zip(&ranks)
        .map(|(n, r)| (*n, &r[..]))
        .collect();
    let errors: Vec<&[f64]> = stds.iter().map(|s| &s[..]).collect();
    let bars = BarPlot {
        title: "accuracy rankings over 40 meshes (1 = best)",
        y_desc: "mean rank",
        groups: &groups,
        series: &series,
        errors: Some(&errors),
        y_range: Some((0.0, 5.0)),
    };
    let rgb = render_bars(&bars)?;
    save_png(&dir.join("bars.png"), &rgb, WIDTH, HEIGHT)?;
    println!("pictures in {}", dir.display());
    Ok(())
}
