//! End-to-end tests of `vcvt animate track` on the fixtures (no `../shared`): bad input exits 2
//! naming the problem, a short sequence writes every file of the contract, a seed fixes the
//! poses.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vcvt-animate-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn track(gltf: &str, extra: &[&str], out: &Path) -> Output {
    let mut args = vec![
        "animate".to_string(),
        "track".into(),
        "--gltf".into(),
        fixture(gltf),
        "--out".into(),
        out.to_string_lossy().into_owned(),
        "--quiet".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    vcvt(&args)
}

fn vcvt(args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vcvt"))
        .args(args)
        .output()
        .expect("run vcvt")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit status 2 with a message containing every one of `words`.
fn refused(o: &Output, words: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {e}");
    for w in words {
        assert!(e.contains(w), "'{w}' not in: {e}");
    }
}

#[test]
fn a_gltf_without_skin_is_refused() {
    let out = out_dir("noskin");
    let o = track("static-cube.gltf", &[], &out);
    refused(&o, &["static-cube.gltf", "skin"]);
}

#[test]
fn an_unknown_animation_is_refused_with_the_names() {
    let out = out_dir("unknown");
    let o = track("skinned-bar.gltf", &["--animation", "Dance"], &out);
    refused(&o, &["Dance", "Bend", "Hold"]);
}

#[test]
fn an_empty_frame_range_is_refused() {
    let out = out_dir("empty");
    let o = track("skinned-bar.gltf", &["--frames", "5:2"], &out);
    refused(&o, &["5:2", "empty"]);
}

#[test]
fn more_patches_than_cells_is_refused() {
    let out = out_dir("patches");
    let o = track(
        "skinned-bar.gltf",
        &["--cells", "50", "--patches", "60"],
        &out,
    );
    refused(&o, &["60", "50", "patches"]);
}

const SMALL: [&str; 14] = [
    "--animation",
    "Bend",
    "--frames",
    "0:4",
    "--cells",
    "300",
    "--patches",
    "12",
    "--template-iters",
    "20",
    "--surface-points",
    "1500",
    "--threads",
    "1",
];

#[test]
fn a_short_sequence_writes_the_contract_and_is_deterministic() {
    let (a, b) = (out_dir("run-a"), out_dir("run-b"));
    let oa = track("skinned-bar.gltf", &SMALL, &a);
    assert!(oa.status.success(), "stderr: {}", stderr(&oa));
    let json: serde_json::Value =
        serde_json::from_slice(&oa.stdout).expect("one JSON line on stdout");
    for key in [
        "frames",
        "cells",
        "patches",
        "surface_error_mean",
        "surface_error_max",
        "point_error_mean",
        "decompose_seconds_per_frame",
        "track_seconds_per_frame",
    ] {
        assert!(json.get(key).is_some(), "no {key} in {json}");
    }
    assert_eq!(json["frames"], 5);
    let template = std::fs::read_to_string(a.join("template.csv")).unwrap();
    assert!(template.starts_with("index,volume,cx,cy,cz,boundary,g,patch\n"));
    assert_eq!(template.lines().count(), 301);
    let poses = std::fs::read_to_string(a.join("poses.csv")).unwrap();
    assert!(poses.starts_with("frame,patch,qw,qx,qy,qz,tx,ty,tz\n"));
    assert_eq!(poses.lines().count(), 1 + 5 * 12);
    for k in 0..5 {
        let obj = a.join(format!("frames/{k:04}.obj"));
        assert!(obj.exists(), "{} missing", obj.display());
    }
    // the template's frame is tracked to itself
    let e0 = std::fs::read_to_string(a.join("errors.csv")).unwrap();
    let first: Vec<f64> = e0
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|f| f.parse().unwrap())
        .collect();
    assert!(first[1] < 0.05, "frame 0's surface error {} h", first[1]);
    let ob = track("skinned-bar.gltf", &SMALL, &b);
    assert!(ob.status.success(), "stderr: {}", stderr(&ob));
    assert_eq!(poses, std::fs::read_to_string(b.join("poses.csv")).unwrap());
    for d in [a, b] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Ghosts of the tracked cells, and the tracked cells morphed into themselves (outer cells
/// to inner ones): both written as glTF the `gltf` crate reads back.
fn persistence_and_morph(dir: &Path, cells: usize) {
    let glb = dir.join("ghosts.glb");
    let glb_arg = glb.to_string_lossy().into_owned();
    let args = [
        "--effect",
        "persistence",
        "--duration",
        "0.4",
        "--out",
        &glb_arg,
    ];
    let p = simulate(dir, &args);
    assert!(p.status.success(), "stderr: {}", stderr(&p));
    let json: serde_json::Value = serde_json::from_slice(&p.stdout).expect("one JSON line");
    // a ghost every 0.1 s before the end: at 0.1, 0.2, 0.3 s
    assert_eq!(json["ghosts"], 3, "{json}");
    assert_eq!(json["released"], 0, "{json}");
    let (doc, _, _) = gltf::import(&glb).expect("the glTF reads back");
    assert_eq!(doc.nodes().count(), 4 * cells);
    assert_eq!(
        doc.meshes().count(),
        cells,
        "the ghosts share the cells' meshes"
    );
    let glb = dir.join("morph.glb");
    let glb_arg = glb.to_string_lossy().into_owned();
    let target = dir.to_string_lossy().into_owned();
    let args = ["--effect", "morph", "--target", &target, "--out", &glb_arg];
    let m = simulate(dir, &args);
    assert!(m.status.success(), "stderr: {}", stderr(&m));
    let json: serde_json::Value = serde_json::from_slice(&m.stdout).expect("one JSON line");
    assert_eq!(json["cells"].as_u64().unwrap() as usize, cells, "{json}");
    assert!(json["morph_seconds"].as_f64().unwrap() > 0.0, "{json}");
    let (doc, _, _) = gltf::import(&glb).expect("the glTF reads back");
    assert_eq!(doc.nodes().count(), cells);
    let mesh = doc.meshes().next().unwrap();
    assert_eq!(mesh.primitives().next().unwrap().morph_targets().count(), 1);
    // translation, rotation and the morph's weight of every cell
    let channels = doc.animations().next().unwrap().channels().count();
    assert_eq!(channels, 3 * cells);
    refused(&simulate(dir, &["--effect", "morph"]), &["--target"]);
}

fn simulate(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "animate".to_string(),
        "simulate".into(),
        dir.to_string_lossy().into_owned(),
        "--quiet".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    vcvt(&args)
}

#[test]
fn simulate_erodes_the_tracked_cells_into_an_animated_gltf_and_checks_its_input() {
    let dir = out_dir("sim");
    let o = track("skinned-bar.gltf", &SMALL, &dir);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let glb = dir.join("eroded.glb");
    let glb_arg = glb.to_string_lossy().into_owned();
    let pictures = dir.join("png");
    let png_arg = pictures.to_string_lossy().into_owned();
    let args = [
        "--effect",
        "erosion",
        "--duration",
        "0.4",
        "--out",
        &glb_arg,
        "--frames-png",
        &png_arg,
    ];
    let s = simulate(&dir, &args);
    assert!(s.status.success(), "stderr: {}", stderr(&s));
    let json: serde_json::Value = serde_json::from_slice(&s.stdout).expect("one JSON line");
    for key in ["cells", "steps", "seconds_per_step", "released"] {
        assert!(json.get(key).is_some(), "no {key} in {json}");
    }
    let cells = json["cells"].as_u64().unwrap() as usize;
    assert!(cells > 250, "{json}");
    assert_eq!(json["steps"], 48);
    // erosion releases every cell within 90 % of the duration
    assert_eq!(json["released"].as_u64().unwrap() as usize, cells, "{json}");
    assert!(pictures.join("contact.png").is_file() && pictures.join("0000.png").is_file());
    let (doc, _, _) = gltf::import(&glb).expect("the glTF reads back");
    assert_eq!(doc.nodes().count(), cells);
    assert_eq!(
        doc.animations().next().unwrap().channels().count(),
        2 * cells
    );
    // the pendulum breaks some cells, not all
    let r = simulate(
        &dir,
        &[
            "--effect",
            "rupture",
            "--duration",
            "0.8",
            "--out",
            &glb_arg,
        ],
    );
    assert!(r.status.success(), "stderr: {}", stderr(&r));
    let json: serde_json::Value = serde_json::from_slice(&r.stdout).expect("one JSON line");
    let released = json["released"].as_u64().unwrap() as usize;
    assert!(released > 0 && released < cells, "{json}");
    persistence_and_morph(&dir, cells);
    // bad input: no track.json; a template that is not the tracked one; a broken pose line
    let empty = out_dir("sim-empty");
    std::fs::create_dir_all(&empty).unwrap();
    refused(&simulate(&empty, &["--effect", "hold"]), &["track.json"]);
    let poses = std::fs::read_to_string(dir.join("poses.csv")).unwrap();
    let broken = poses.replacen("\n0,3,", "\n0,x,", 1);
    std::fs::write(dir.join("poses.csv"), &broken).unwrap();
    refused(
        &simulate(&dir, &["--effect", "hold"]),
        &["poses.csv:5", "patch 'x'"],
    );
    std::fs::write(dir.join("poses.csv"), &poses).unwrap();
    let template = std::fs::read_to_string(dir.join("template.csv")).unwrap();
    std::fs::write(
        dir.join("template.csv"),
        template.replacen(",1\n", ",0\n", 1),
    )
    .unwrap();
    refused(
        &simulate(&dir, &["--effect", "hold"]),
        &["template.csv", "differs"],
    );
    refused(
        &simulate(&dir, &["--effect", "hold", "--dt", "0"]),
        &["--dt"],
    );
    for d in [dir, empty] {
        let _ = std::fs::remove_dir_all(d);
    }
}
