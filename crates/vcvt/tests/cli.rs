//! End-to-end tests of the `vcvt` binary: exit status, stdout JSON, stderr messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh directory under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let k = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!(
            "vcvt-cli-{}-{}-{k}-{tag}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_nanos())
                .unwrap_or(0)
        ));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn vcvt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vcvt"))
        .args(args)
        .output()
        .expect("run vcvt")
}

fn delaunay(path: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["delaunay", path.to_str().unwrap()];
    args.extend_from_slice(extra);
    vcvt(&args)
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The single JSON line of a successful run.
fn json(o: &Output) -> serde_json::Value {
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(o));
    let out = stdout(o);
    assert_eq!(out.lines().count(), 1, "exactly one line: {out:?}");
    assert!(out.ends_with('\n'));
    serde_json::from_str(out.trim_end()).expect("valid JSON")
}

fn count(v: &serde_json::Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("{key} missing or not a count in {v}"))
}

/// Cube corners plus interior points of a small deterministic sequence.
fn cube_and_interior(interior: usize) -> String {
    let mut s = String::from("# unit cube corners\n");
    for i in 0..8 {
        s += &format!("{} {} {}\n", i & 1, (i >> 1) & 1, (i >> 2) & 1);
    }
    s += "\n# interior\n";
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        0.05 + 0.9 * (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..interior {
        let (a, b, c) = (next(), next(), next());
        s += &format!("{a:.17} {b:.17e} {c} # p\n");
    }
    s
}

#[test]
fn cube_with_interior_points() {
    let dir = TempDir::new("cube");
    let f = dir.file("cube.xyz", &cube_and_interior(50));
    let o = delaunay(&f, &["--quiet"]);
    let v = json(&o);
    assert_eq!(count(&v, "points"), 58);
    assert_eq!(count(&v, "distinct"), 58);
    assert_eq!(count(&v, "duplicates"), 0);
    assert!(count(&v, "tets") > 0);
    assert!(count(&v, "threads") >= 1);
    let secs = v["seconds"].as_f64().expect("seconds");
    assert!((0.0..60.0).contains(&secs));
    assert!(stderr(&o).is_empty(), "--quiet: {}", stderr(&o));
}

#[test]
fn single_tetrahedron_and_logs_on_stderr() {
    let dir = TempDir::new("tet");
    let f = dir.file("tet.xyz", "0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
    let o = delaunay(&f, &[]);
    let v = json(&o);
    assert_eq!(count(&v, "tets"), 1);
    // Without --quiet logs go to stderr, stdout stays one JSON line (checked by `json`).
    assert!(stderr(&o).contains("4 points"), "{}", stderr(&o));
}

#[test]
fn duplicates_are_counted() {
    let dir = TempDir::new("dups");
    let mut text = cube_and_interior(20);
    text += "0 0 0\n1 1 1\n1.0 1.0 1e0\n";
    let f = dir.file("dups.xyz", &text);
    let v = json(&delaunay(&f, &["-q"]));
    assert_eq!(count(&v, "points"), 31);
    assert_eq!(count(&v, "distinct"), 28);
    assert_eq!(count(&v, "duplicates"), 3);
    assert!(count(&v, "distinct") < count(&v, "points"));
}

#[test]
fn coplanar_input_is_bad_input() {
    let dir = TempDir::new("plane");
    let f = dir.file(
        "plane.xyz",
        "0 0 0\n1 0 0\n0 1 0\n1 1 0\n0.5 0.25 0\n0.3 0.7 0\n",
    );
    let o = delaunay(&f, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stdout(&o).is_empty());
    let err = stderr(&o);
    assert!(
        err.contains("plane.xyz") && err.contains("coplanar"),
        "{err}"
    );
}

#[test]
fn degenerate_sets_are_bad_input() {
    let dir = TempDir::new("degen");
    for (name, text, word) in [
        ("empty.xyz", "# nothing\n", "distinct"),
        ("three.xyz", "0 0 0\n1 0 0\n0 1 0\n0 0 0\n", "distinct"),
        (
            "line.xyz",
            "0 0 0\n1 1 1\n2 2 2\n3 3 3\n-1 -1 -1\n",
            "collinear",
        ),
    ] {
        let f = dir.file(name, text);
        let o = delaunay(&f, &[]);
        assert_eq!(o.status.code(), Some(2), "{name}");
        let err = stderr(&o);
        assert!(err.contains(name) && err.contains(word), "{name}: {err}");
    }
}

#[test]
fn malformed_lines_name_file_and_line() {
    let dir = TempDir::new("bad");
    let good = "0 0 0\n1 0 0\n# comment\n0 1 0\n";
    for (name, bad, line, what) in [
        ("two.xyz", "1 2\n", 5, "expected 3 coordinates, found 2"),
        (
            "four.xyz",
            "1 2 3 4\n",
            5,
            "expected 3 coordinates, found 4",
        ),
        ("word.xyz", "1 abc 3\n", 5, "'abc' is not a number"),
        ("nan.xyz", "1 2 nan\n", 5, "coordinate is NaN"),
        ("inf.xyz", "1 -inf 2\n", 5, "infinite"),
    ] {
        let f = dir.file(name, &format!("{good}{bad}0 0 1\n"));
        let o = delaunay(&f, &[]);
        assert_eq!(o.status.code(), Some(2), "{name}");
        assert!(stdout(&o).is_empty());
        let err = stderr(&o);
        assert!(err.contains(&format!("{name}:{line}:")), "{name}: {err}");
        assert!(err.contains(what), "{name}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn out_of_range_coordinate_is_mapped_to_its_line() {
    // Finite but beyond the exact predicates' range: rejected by delaunay3 by point index,
    // reported by line.
    let dir = TempDir::new("range");
    let f = dir.file(
        "big.xyz",
        "# c\n0 0 0\n\n1 0 0\n0 1 0 # x\n0 0 1e300\n1 1 1\n",
    );
    let o = delaunay(&f, &[]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("big.xyz:6:") && err.contains("z coordinate"),
        "{err}"
    );
}

#[test]
fn missing_file_is_bad_input() {
    let dir = TempDir::new("missing");
    let f = dir.0.join("nope.xyz");
    let o = delaunay(&f, &[]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains(&format!("cannot read {}", f.display()))
            && err.contains("No such file or directory"),
        "{err}"
    );
    // A directory is not a points file either.
    let o = delaunay(&dir.0, &[]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn thread_counts_give_the_same_triangulation() {
    let dir = TempDir::new("threads");
    let f = dir.file("pts.xyz", &cube_and_interior(3000));
    let one = json(&delaunay(&f, &["--threads", "1", "-q"]));
    let two = json(&delaunay(&f, &["--threads", "2", "-q", "--seed", "7"]));
    let all = json(&delaunay(&f, &["-q"]));
    assert_eq!(count(&one, "threads"), 1);
    assert_eq!(count(&two, "threads"), 2);
    assert!(count(&one, "tets") > 3000);
    assert_eq!(count(&one, "tets"), count(&two, "tets"));
    assert_eq!(count(&one, "tets"), count(&all, "tets"));
    assert_eq!(count(&one, "distinct"), 3008);
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        &[][..],
        &["delaunay"][..],
        &["sample", "x"][..],
        &["cvt"][..],
        &["delaunay", "x.xyz", "--threads", "many"][..],
        &["delaunay", "x.xyz", "--bogus"][..],
    ] {
        let o = vcvt(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stdout(&o).is_empty());
    }
    let o = vcvt(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(stdout(&o).contains("delaunay"));
}

/// The unit cube `[0, 1]^3` as an OBJ (outward, or inward with `flip`), optionally without
/// its last triangle.
fn cube_obj(flip: bool, open: bool) -> String {
    let mut s = String::from("# unit cube\n");
    for k in 0..8 {
        s += &format!("v {} {} {}\n", k & 1, (k >> 1) & 1, (k >> 2) & 1);
    }
    let quads = [
        [1, 5, 7, 3],
        [2, 4, 8, 6],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 3, 4, 2],
        [5, 6, 8, 7],
    ];
    let mut tris = Vec::new();
    for [a, b, c, d] in quads {
        tris.push([a, b, c]);
        tris.push([a, c, d]);
    }
    if open {
        tris.pop();
    }
    for [a, b, c] in tris {
        if flip {
            s += &format!("f {a} {c} {b}\n");
        } else {
            s += &format!("f {a} {b} {c}\n");
        }
    }
    s
}

/// Parses `x y z` lines; every point strictly inside or on the upper faces of the unit cube.
fn cube_points(text: &str) -> Vec<[f64; 3]> {
    text.lines()
        .map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .map(|f| f.parse().expect("a number"))
                .collect();
            assert_eq!(v.len(), 3, "{l}");
            assert!(v.iter().all(|&x| x > 0.0 && x <= 1.0), "{l}");
            [v[0], v[1], v[2]]
        })
        .collect()
}

#[test]
fn sample_writes_points_file_and_json() {
    let dir = TempDir::new("sample");
    let mesh = dir.file("cube.obj", &cube_obj(false, false));
    let out = dir.0.join("pts.xyz");
    let run = |seed: &str| {
        let o = vcvt(&[
            "sample",
            "--mesh",
            mesh.to_str().unwrap(),
            "--n",
            "500",
            "--seed",
            seed,
            "-o",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        let v = json(&o);
        assert!(stderr(&o).is_empty(), "--quiet: {}", stderr(&o));
        assert_eq!(count(&v, "points"), 500);
        let secs = v["seconds"].as_f64().expect("seconds");
        assert!((0.0..60.0).contains(&secs));
        std::fs::read_to_string(&out).unwrap()
    };
    let a = run("3");
    let pts = cube_points(&a);
    assert_eq!(pts.len(), 500);
    let mean = pts.iter().map(|p| p[0] + p[1] + p[2]).sum::<f64>() / 1500.0;
    assert!((mean - 0.5).abs() < 0.05, "{mean}");
    assert_eq!(run("3"), a, "same seed, same points");
    assert_ne!(run("4"), a);
    // the points file is a valid input of the other commands
    let v = json(&delaunay(&out, &["-q"]));
    assert_eq!(count(&v, "points"), 500);
}

#[test]
fn sample_to_stdout_keeps_json_on_stderr() {
    let dir = TempDir::new("sample-stdout");
    let mesh = dir.file("inward.obj", &cube_obj(true, false));
    let o = vcvt(&["sample", "--mesh", mesh.to_str().unwrap(), "-n", "40"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let pts = cube_points(&stdout(&o));
    assert_eq!(pts.len(), 40);
    let err = stderr(&o);
    assert!(
        err.contains("inward.obj") && err.contains("flipped"),
        "warning expected: {err}"
    );
    let last = err.lines().last().expect("a JSON line");
    let v: serde_json::Value = serde_json::from_str(last).expect("JSON");
    assert_eq!(count(&v, "points"), 40);
    assert_eq!(count(&v, "seed"), 0);
    assert!((v["volume"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    // default seed 0 == --seed 0, and --quiet keeps only the JSON line on stderr
    let q = vcvt(&[
        "sample",
        "--mesh",
        mesh.to_str().unwrap(),
        "-n",
        "40",
        "--seed",
        "0",
        "-q",
    ]);
    assert_eq!(stdout(&q), stdout(&o));
    assert_eq!(stderr(&q).lines().count(), 1, "{}", stderr(&q));
}

#[test]
fn sample_bad_meshes_exit_2_naming_the_file() {
    let dir = TempDir::new("sample-bad");
    let open = dir.file("open.obj", &cube_obj(false, true));
    let bad_line = dir.file("broken.obj", "v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n");
    let missing = dir.0.join("missing.ply");
    let unknown = dir.file("mesh.stl", "solid x\n");
    for (path, words) in [
        (&open, &["open.obj", "not closed", "3 boundary edges"][..]),
        (&bad_line, &["broken.obj:3:", "'zero' is not a number"][..]),
        (&missing, &["cannot read", "missing.ply"][..]),
        (&unknown, &["mesh.stl", "unsupported"][..]),
    ] {
        let out = dir.0.join("never.xyz");
        let o = vcvt(&[
            "sample",
            "--mesh",
            path.to_str().unwrap(),
            "--n",
            "10",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}: {}",
            path.display(),
            stderr(&o)
        );
        assert!(stdout(&o).is_empty());
        assert!(!out.exists(), "no output for bad input");
        let err = stderr(&o);
        for w in words {
            assert!(err.contains(w), "{w:?} not in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
    // a usage error: --n missing
    let o = vcvt(&["sample", "--mesh", open.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}
