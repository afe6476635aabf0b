//! Skinned sequences: samplers, linear blend skinning, material points, the Fox.

use animate::skin::{BarSpec, Skinned};
use std::path::PathBuf;

/// The Fox of the shared data set, or a printed skip.
fn fox() -> Option<PathBuf> {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared"))
        .join("models/animated/Fox.glb");
    if p.exists() {
        Some(p)
    } else {
        test_skip::skip_or_fail("shared", &format!("{} is absent", p.display()));
        None
    }
}

#[test]
fn fox_facts() {
    let Some(path) = fox() else { return };
    let s = Skinned::from_gltf(&path, None).unwrap();
    let r = s.rest();
    let (lo, hi) = r.bbox();
    println!(
        "Fox: {} vertices, {} triangles after merging, bbox {:?}, merge {:?}",
        r.vertices.len(),
        r.triangles.len(),
        hi - lo,
        s.merge_report()
    );
    for name in s.animations() {
        let a = Skinned::from_gltf(&path, Some(name)).unwrap();
        let s0 = a.surface(0.0);
        let (lo, hi) = s0.bbox();
        println!(
            "{name}: {} s, frame 0 bbox {:?} volume {} rest volume {}",
            a.duration(),
            hi - lo,
            s0.volume(),
            r.volume()
        );
    }
}

#[test]
fn bar_loads() {
    let s = Skinned::procedural_bar(BarSpec::default()).unwrap();
    for k in 0..=10 {
        let t = k as f64 / 10.0;
        let (_, r) = geometry::mesh::validate(s.surface(t)).unwrap();
        println!("t {t}: volume {}", r.volume);
    }
}
