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
        // `cvt` alone runs the built-in ball (issue 16); a bad count is still a usage error
        &["cvt", "--sites", "many"][..],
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

/// The 64 sites `((i + 0.5) / 4, (j + 0.5) / 4, (k + 0.5) / 4)`, in `i, j, k` order.
fn lattice_sites() -> (String, Vec<[f64; 3]>) {
    let mut text = String::from("# 4 x 4 x 4 lattice\n");
    let mut sites = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..4 {
                let p = [i, j, k].map(|a| (a as f64 + 0.5) / 4.0);
                text += &format!("{} {} {}\n", p[0], p[1], p[2]);
                sites.push(p);
            }
        }
    }
    (text, sites)
}

fn clip(args: &[&str]) -> Output {
    let mut all = vec!["clip"];
    all.extend_from_slice(args);
    vcvt(&all)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn float(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing or not a number in {v}"))
}

/// The rows of a per-cell CSV after its header (checked): index, volume, cx, cy, cz,
/// boundary, g.
fn csv_rows(path: &Path) -> Vec<(usize, f64, [f64; 3], u8, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("index,volume,cx,cy,cz,boundary,g"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 7, "{l}");
            let x = |k: usize| f[k].parse::<f64>().unwrap_or_else(|_| panic!("{l}"));
            (
                f[0].parse().unwrap(),
                x(1),
                [x(2), x(3), x(4)],
                f[5].parse().unwrap(),
                x(6),
            )
        })
        .collect()
}

/// The values of the VTU DataArray `name`.
fn vtu_array(xml: &str, name: &str) -> Vec<f64> {
    let tag = format!(r#"Name="{name}""#);
    let body = &xml[xml.find(&tag).unwrap_or_else(|| panic!("no {name}"))..];
    let body = &body[body.find('>').unwrap() + 1..];
    let body = &body[..body.find("</DataArray>").unwrap()];
    body.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

#[test]
fn clip_cube_lattice_json_and_csv() {
    let dir = TempDir::new("clip-cube");
    let mesh = dir.file("cube.obj", &cube_obj(false, false));
    let (text, sites) = lattice_sites();
    let sites_file = dir.file("lattice.xyz", &text);
    let csv = dir.0.join("cells.csv");
    let o = clip(&[
        "--mesh",
        s(&mesh),
        "--sites",
        s(&sites_file),
        "--out",
        s(&csv),
        "--quiet",
    ]);
    let v = json(&o);
    assert!(stderr(&o).is_empty(), "--quiet: {}", stderr(&o));
    assert_eq!(count(&v, "cells"), 64);
    assert_eq!(count(&v, "boundary_cells"), 64 - 8);
    assert_eq!(count(&v, "empty_cells"), 0);
    assert_eq!(count(&v, "duplicate_sites"), 0);
    assert_eq!(count(&v, "dimension"), 3);
    assert!((float(&v, "volume") - 1.0).abs() < 1e-12, "{v}");
    assert!((float(&v, "domain_volume") - 1.0).abs() < 1e-12, "{v}");
    assert!((float(&v, "g_mean") - 1.0 / 12.0).abs() < 1e-12, "{v}");
    assert!((float(&v, "g_max") - 1.0 / 12.0).abs() < 1e-12, "{v}");
    assert!((0.0..60.0).contains(&float(&v, "seconds")));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 65);
    let rows = csv_rows(&csv);
    for (k, (index, volume, c, boundary, g)) in rows.iter().enumerate() {
        assert_eq!(*index, k);
        assert!((volume - 1.0 / 64.0).abs() < 1e-12, "row {k}: {volume}");
        for a in 0..3 {
            assert!((c[a] - sites[k][a]).abs() < 1e-12, "row {k}: {c:?}");
        }
        let interior = sites[k].iter().all(|&x| x > 0.25 && x < 0.75);
        assert_eq!(*boundary, u8::from(!interior), "row {k}");
        assert!((g - 1.0 / 12.0).abs() < 1e-12, "row {k}: {g}");
    }
}

#[test]
fn clip_writes_vtu_and_obj() {
    let dir = TempDir::new("clip-vtu");
    let mesh = dir.file("cube.obj", &cube_obj(false, false));
    let (text, _) = lattice_sites();
    let sites_file = dir.file("lattice.xyz", &text);
    let (vtu, obj, obj1) = (
        dir.0.join("cells.vtu"),
        dir.0.join("cells.obj"),
        dir.0.join("full.obj"),
    );
    let o = clip(&[
        "--mesh",
        s(&mesh),
        "--sites",
        s(&sites_file),
        "--vtu",
        s(&vtu),
        "--obj",
        s(&obj),
    ]);
    let v = json(&o);
    assert_eq!(count(&v, "cells"), 64);
    // Logs (not --quiet) name the outputs.
    assert!(stderr(&o).contains("cells.vtu"), "{}", stderr(&o));
    let xml = std::fs::read_to_string(&vtu).unwrap();
    assert!(xml.contains(r#"NumberOfCells="64""#));
    let types = vtu_array(&xml, "types");
    assert_eq!(types, vec![42.0; 64]);
    let points = vtu_array(&xml, "Points");
    let offsets = vtu_array(&xml, "offsets");
    assert_eq!(offsets.len(), 64);
    assert_eq!(*offsets.last().unwrap() as usize * 3, points.len());
    let faces = vtu_array(&xml, "faces");
    let face_offsets = vtu_array(&xml, "faceoffsets");
    assert_eq!(face_offsets.len(), 64);
    assert_eq!(*face_offsets.last().unwrap() as usize, faces.len());
    let mut site: Vec<f64> = vtu_array(&xml, "site");
    site.sort_by(f64::total_cmp);
    assert_eq!(site, (0..64).map(f64::from).collect::<Vec<_>>());
    // Volume of the polyhedra by the divergence theorem: the cube.
    let pt = |i: f64| {
        let i = i as usize * 3;
        [points[i], points[i + 1], points[i + 2]]
    };
    let (mut k, mut total) = (0usize, 0.0);
    for &end in &face_offsets {
        let nf = faces[k] as usize;
        k += 1;
        for _ in 0..nf {
            assert_eq!(faces[k], 3.0);
            let [a, b, c] = [pt(faces[k + 1]), pt(faces[k + 2]), pt(faces[k + 3])];
            total += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]))
                / 6.0;
            k += 4;
        }
        assert_eq!(k, end as usize);
    }
    assert!((total - 1.0).abs() < 1e-12, "{total}");

    // OBJ: 64 groups, shrunk (default 0.9) strictly inside the cube.
    let text = std::fs::read_to_string(&obj).unwrap();
    assert_eq!(
        text.lines().filter(|l| l.starts_with("g cell_")).count(),
        64
    );
    let coords = |text: &str| -> Vec<[f64; 3]> {
        text.lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f64> = l.split(' ').map(|x| x.parse().unwrap()).collect();
                [c[0], c[1], c[2]]
            })
            .collect()
    };
    let shrunk = coords(&text);
    assert!(shrunk.iter().flatten().all(|&x| x > 0.0 && x < 1.0));
    // --shrink 1: the cells themselves, faces 1-based and outward (total volume 1).
    let o = clip(&[
        "--mesh",
        s(&mesh),
        "--sites",
        s(&sites_file),
        "--obj",
        s(&obj1),
        "--shrink",
        "1",
        "-q",
    ]);
    json(&o);
    let text = std::fs::read_to_string(&obj1).unwrap();
    let vs = coords(&text);
    assert_eq!(vs.len(), shrunk.len());
    assert!(vs.iter().flatten().any(|&x| x == 0.0 || x == 1.0));
    let mut total = 0.0;
    for l in text.lines().filter_map(|l| l.strip_prefix("f ")) {
        let ids: Vec<usize> = l.split(' ').map(|x| x.parse().unwrap()).collect();
        assert_eq!(ids.len(), 3);
        assert!(ids.iter().all(|&i| (1..=vs.len()).contains(&i)), "{l}");
        let [a, b, c] = [vs[ids[0] - 1], vs[ids[1] - 1], vs[ids[2] - 1]];
        total += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]))
            / 6.0;
    }
    assert!((total - 1.0).abs() < 1e-12, "{total}");
}

/// `n` pseudo-random 2D points in `[lo, hi]^2`.
fn random_sites2(n: usize, lo: f64, hi: f64) -> String {
    let mut x: u64 = 0x2545_F491_4F6C_DD1D;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        lo + (hi - lo) * (x >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(|_| format!("{} {}\n", next(), next())).collect()
}

#[test]
fn clip_polygon_areas_sum_to_the_polygon() {
    let dir = TempDir::new("clip-2d");
    // The square [0, 2] x [0, 1], clockwise (either orientation is accepted).
    let poly = dir.file("square.txt", "# square\n0 0\n0 1\n2 1\n2 0\n");
    // Some sites outside: their cells may be empty.
    let sites = dir.file("sites.xy", &random_sites2(300, -0.3, 2.3));
    let (csv, vtu, obj) = (
        dir.0.join("c.csv"),
        dir.0.join("c.vtu"),
        dir.0.join("c.obj"),
    );
    let o = clip(&[
        "--polygon",
        s(&poly),
        "--sites",
        s(&sites),
        "--out",
        s(&csv),
        "--vtu",
        s(&vtu),
        "--obj",
        s(&obj),
        "-q",
    ]);
    let v = json(&o);
    assert_eq!(count(&v, "cells"), 300);
    assert_eq!(count(&v, "dimension"), 2);
    assert!((float(&v, "domain_volume") - 2.0).abs() < 1e-12, "{v}");
    assert!((float(&v, "volume") - 2.0).abs() < 1e-12, "{v}");
    let g_mean = float(&v, "g_mean");
    assert!(g_mean > 0.08 && g_mean < 0.2, "{v}");
    let rows = csv_rows(&csv);
    assert_eq!(rows.len(), 300);
    let total: f64 = rows.iter().map(|r| r.1).sum();
    assert!((total - 2.0).abs() < 1e-12, "{total}");
    let empty: Vec<_> = rows.iter().filter(|r| r.1 == 0.0).collect();
    assert!(!empty.is_empty(), "some sites are far outside");
    assert_eq!(empty.len() as u64, count(&v, "empty_cells"));
    assert!(empty.iter().all(|r| r.4.is_nan()));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.contains(",nan\n"));
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.0, k);
        assert_eq!(r.2[2], 0.0);
        if r.1 > 0.0 {
            assert!(r.2[0] >= 0.0 && r.2[0] <= 2.0 && r.2[1] >= 0.0 && r.2[1] <= 1.0);
        }
    }
    // One polygon per non-empty cell (a rectangle's cells are convex: one loop each).
    let nonempty = 300 - empty.len();
    let xml = std::fs::read_to_string(&vtu).unwrap();
    assert_eq!(vtu_array(&xml, "types"), vec![7.0; nonempty]);
    assert!(vtu_array(&xml, "Points").chunks(3).all(|p| p[2] == 0.0));
    let text = std::fs::read_to_string(&obj).unwrap();
    assert_eq!(
        text.lines().filter(|l| l.starts_with("g cell_")).count(),
        nonempty
    );
    assert_eq!(
        text.lines().filter(|l| l.starts_with("f ")).count(),
        nonempty
    );
}

#[test]
fn clip_does_not_depend_on_threads_and_flips_an_inward_mesh() {
    let dir = TempDir::new("clip-threads");
    let mesh = dir.file("inward.obj", &cube_obj(true, false));
    // Small input: the Delaunay triangulation inside runs sequentially; with its parallel
    // insertion (rounds of 4096 points per thread and more) the last bits of the moments can
    // differ between runs.
    let pts = cube_and_interior(300);
    let sites = dir.file("pts.xyz", &pts);
    let (a, b) = (dir.0.join("a.csv"), dir.0.join("b.csv"));
    let o = clip(&[
        "--mesh",
        s(&mesh),
        "--sites",
        s(&sites),
        "-o",
        s(&a),
        "--threads",
        "1",
    ]);
    let v = json(&o);
    assert_eq!(count(&v, "threads"), 1);
    let err = stderr(&o);
    assert!(
        err.contains("inward.obj") && err.contains("flipped"),
        "{err}"
    );
    assert!((float(&v, "volume") - 1.0).abs() < 1e-12, "{v}");
    let w = json(&clip(&[
        "--mesh",
        s(&mesh),
        "--sites",
        s(&sites),
        "-o",
        s(&b),
        "-j",
        "2",
        "-q",
    ]));
    assert_eq!(count(&w, "threads"), 2);
    assert_eq!(
        std::fs::read_to_string(&a).unwrap(),
        std::fs::read_to_string(&b).unwrap()
    );
    assert_eq!(v["g_mean"], w["g_mean"]);
}

#[test]
fn clip_bad_sites_exit_2_naming_the_line() {
    let dir = TempDir::new("clip-bad-sites");
    let mesh = dir.file("cube.obj", &cube_obj(false, false));
    let poly = dir.file("square.txt", "0 0\n1 0\n1 1\n0 1\n");
    let good3 = "# sites\n0.5 0.5 0.5\n\n0.25 0.25 0.25\n";
    let good2 = "# sites\n0.5 0.5\n\n0.25 0.25\n";
    for (shape, name, text, words) in [
        (
            &mesh,
            "word.xyz",
            format!("{good3}0.1 0.x 0.3\n"),
            &["word.xyz:5:", "'0.x' is not a number"][..],
        ),
        (
            &mesh,
            "flat.xyz",
            format!("{good3}0.1 0.2\n"),
            &["flat.xyz:5:", "expected 3 coordinates, found 2"][..],
        ),
        (
            &mesh,
            "big.xyz",
            format!("{good3}0.1 0.2 1e300\n"),
            &["big.xyz:5:", "z coordinate", "range"][..],
        ),
        (
            &mesh,
            "none.xyz",
            "# nothing\n\n".to_string(),
            &["none.xyz", "no sites"][..],
        ),
        (
            &poly,
            "three.xy",
            format!("{good2}0.1 0.2 0.3\n"),
            &["three.xy:5:", "expected 2 coordinates, found 3"][..],
        ),
        (
            &poly,
            "nan.xy",
            format!("{good2}\n0.1 nan\n"),
            &["nan.xy:6:", "y coordinate is NaN"][..],
        ),
        (
            &poly,
            "tiny.xy",
            format!("{good2}1e-300 0.5\n"),
            &["tiny.xy:5:", "x coordinate"][..],
        ),
    ] {
        let sites = dir.file(name, &text);
        let out = dir.0.join(format!("{name}.csv"));
        let flag = if shape == &mesh {
            "--mesh"
        } else {
            "--polygon"
        };
        let o = clip(&[flag, s(shape), "--sites", s(&sites), "--out", s(&out)]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(stdout(&o).is_empty());
        assert!(!out.exists(), "{name}: no output for bad input");
        let err = stderr(&o);
        for w in words {
            assert!(err.contains(w), "{name}: {w:?} not in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn clip_bad_shapes_exit_2_naming_the_file() {
    let dir = TempDir::new("clip-bad-shape");
    let sites3 = dir.file("s.xyz", "0.5 0.5 0.5\n");
    let sites2 = dir.file("s.xy", "0.5 0.5\n");
    let missing = dir.0.join("missing.obj");
    let open = dir.file("open.obj", &cube_obj(false, true));
    let missing_poly = dir.0.join("missing.txt");
    let bowtie = dir.file("bowtie.txt", "0 0\n1 1\n1 0\n0 1\n");
    let bad_line = dir.file("bad.txt", "0 0\n1 0\n1 one\n");
    for (flag, shape, sites, words) in [
        (
            "--mesh",
            &missing,
            &sites3,
            &["cannot read", "missing.obj"][..],
        ),
        ("--mesh", &open, &sites3, &["open.obj", "not closed"][..]),
        (
            "--polygon",
            &missing_poly,
            &sites2,
            &["cannot read", "missing.txt"][..],
        ),
        (
            "--polygon",
            &bowtie,
            &sites2,
            &["bowtie.txt", "intersect"][..],
        ),
        ("--polygon", &bad_line, &sites2, &["bad.txt:3:"][..]),
    ] {
        let o = clip(&[flag, s(shape), "--sites", s(sites)]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}: {}",
            shape.display(),
            stderr(&o)
        );
        assert!(stdout(&o).is_empty());
        let err = stderr(&o);
        for w in words {
            assert!(err.contains(w), "{w:?} not in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn clip_usage_errors_exit_2_and_write_failure_exits_1() {
    let dir = TempDir::new("clip-usage");
    let mesh = dir.file("cube.obj", &cube_obj(false, false));
    let poly = dir.file("square.txt", "0 0\n1 0\n1 1\n0 1\n");
    let sites = dir.file("s.xyz", "0.5 0.5 0.5\n");
    let obj = dir.0.join("c.obj");
    let (m, p, st, o) = (s(&mesh), s(&poly), s(&sites), s(&obj));
    for args in [
        &["clip"][..],
        &["clip", "--sites", st][..],
        &["clip", "--mesh", m, "--polygon", p, "--sites", st][..],
        &["clip", "--mesh", m][..],
        &[
            "clip", "--mesh", m, "--sites", st, "--obj", o, "--shrink", "0",
        ][..],
        &[
            "clip", "--mesh", m, "--sites", st, "--obj", o, "--shrink", "1.5",
        ][..],
        &[
            "clip", "--mesh", m, "--sites", st, "--obj", o, "--shrink", "-0.5",
        ][..],
        &[
            "clip", "--mesh", m, "--sites", st, "--obj", o, "--shrink", "nan",
        ][..],
        &["clip", "--mesh", m, "--sites", st, "--shrink", "0.5"][..],
        &["clip", "--mesh", m, "--sites", st, "--threads", "x"][..],
    ] {
        let out = vcvt(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stdout(&out).is_empty());
        assert!(!obj.exists(), "{args:?}");
    }
    let out = vcvt(&[
        "clip", "--mesh", m, "--sites", st, "--obj", o, "--shrink", "0",
    ]);
    assert!(stderr(&out).contains("--shrink"), "{}", stderr(&out));
    // An output that cannot be written: status 1, naming it.
    let bad = dir.0.join("no-such-dir").join("c.vtu");
    let out = clip(&["--mesh", m, "--sites", st, "--vtu", s(&bad)]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stdout(&out).is_empty());
    assert!(stderr(&out).contains("cannot write") && stderr(&out).contains("c.vtu"));
    // A site outside the cube whose cell misses it and a repeated site: empty cells; the
    // site inside owns the whole cube. --shrink 1 is accepted.
    let far = dir.file("far.xyz", "5 5 5\n0.5 0.5 0.5\n5 5 5\n");
    let v = json(&clip(&[
        "--mesh",
        m,
        "--sites",
        s(&far),
        "--obj",
        o,
        "--shrink",
        "1",
        "-q",
    ]));
    assert_eq!(count(&v, "cells"), 3);
    assert_eq!(count(&v, "duplicate_sites"), 1);
    assert_eq!(count(&v, "empty_cells"), 2);
    assert!((float(&v, "volume") - 1.0).abs() < 1e-12);
    assert!((float(&v, "g_mean") - 1.0 / 12.0).abs() < 1e-12);
    let text = std::fs::read_to_string(&obj).unwrap();
    assert_eq!(
        text.lines()
            .filter(|l| l.starts_with("g "))
            .collect::<Vec<_>>(),
        ["g cell_1"]
    );
}

#[test]
fn readme_sample_then_clip_on_the_fixture_cube() {
    // The README's "main job" commands, on the shipped fixture.
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/cube.obj");
    let dir = TempDir::new("readme");
    let sites = dir.0.join("sites.xyz");
    let csv = dir.0.join("cells.csv");
    let vtu = dir.0.join("cells.vtu");
    let v = json(&vcvt(&[
        "sample",
        "--mesh",
        s(&cube),
        "--n",
        "1000",
        "-o",
        s(&sites),
        "-q",
    ]));
    assert_eq!(count(&v, "points"), 1000);
    let v = json(&clip(&[
        "--mesh",
        s(&cube),
        "--sites",
        s(&sites),
        "--out",
        s(&csv),
        "--vtu",
        s(&vtu),
        "-q",
    ]));
    assert_eq!(count(&v, "cells"), 1000);
    assert_eq!(count(&v, "empty_cells"), 0);
    assert!((float(&v, "volume") - 1.0).abs() < 1e-12, "{v}");
    assert_eq!(float(&v, "domain_volume"), 1.0);
    let b = count(&v, "boundary_cells");
    assert!(b > 100 && b < 1000, "{v}");
    assert_eq!(csv_rows(&csv).len(), 1000);
    let xml = std::fs::read_to_string(&vtu).unwrap();
    assert!(xml.contains(r#"NumberOfCells="1000""#));
}

#[test]
fn sample_in_a_polygon_then_clip() {
    let dir = TempDir::new("sample-2d");
    let poly = dir.file("l.txt", "0 0\n2 0\n2 1\n1 1\n1 2\n0 2\n");
    let pts = dir.0.join("p.xy");
    let o = vcvt(&[
        "sample",
        "--polygon",
        s(&poly),
        "--n",
        "400",
        "--seed",
        "5",
        "-o",
        s(&pts),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(count(&v, "points"), 400);
    assert!((float(&v, "volume") - 3.0).abs() < 1e-12, "{v}");
    let text = std::fs::read_to_string(&pts).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 400);
    for l in &lines {
        let c: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
        assert_eq!(c.len(), 2, "2D points: {l}");
        assert!(c[0] >= 0.0 && c[1] >= 0.0 && c[0] <= 2.0 && c[1] <= 2.0);
        assert!(!(c[0] > 1.0 && c[1] > 1.0), "outside the L: {l}");
    }
    let o = clip(&["--polygon", s(&poly), "--sites", s(&pts), "-q"]);
    assert!((float(&json(&o), "volume") - 3.0).abs() < 1e-12);
    // a missing polygon is bad input naming the file
    let o = vcvt(&["sample", "--polygon", "/nonexistent/poly.txt", "--n", "3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("/nonexistent/poly.txt"),
        "{}",
        stderr(&o)
    );
}

// ---------------------------------------------------------------------------------------------
// vcvt regularity

fn regularity(args: &[&str]) -> Output {
    let mut all = vec!["regularity"];
    all.extend_from_slice(args);
    vcvt(&all)
}

/// G of the truncated octahedron, `19 / (192 cbrt 2)`, and of the regular hexagon,
/// `5 / (36 sqrt 3)` (thesis 3.3), computed here independently of the library.
fn g3() -> f64 {
    19.0 / (192.0 * 2f64.cbrt())
}
fn g2() -> f64 {
    5.0 / (36.0 * 3f64.sqrt())
}

/// Asserts that `o` failed with status 2, nothing on stdout, and every `parts` in the message.
fn bad_input(o: &Output, parts: &[&str]) {
    assert_eq!(o.status.code(), Some(2), "stderr: {}", stderr(o));
    assert!(o.stdout.is_empty(), "stdout: {}", stdout(o));
    let err = stderr(o);
    for p in parts {
        assert!(err.contains(p), "{p:?} not in {err:?}");
    }
}

/// Mean, median, RMS distance to `gm` and standard deviation of `gs`, computed naively.
fn stats(gs: &[f64], gm: f64) -> (f64, f64, f64, f64) {
    let n = gs.len() as f64;
    let mean = gs.iter().sum::<f64>() / n;
    let mut v = gs.to_vec();
    v.sort_by(f64::total_cmp);
    let k = v.len();
    let median = if k % 2 == 1 {
        v[k / 2]
    } else {
        (v[k / 2 - 1] + v[k / 2]) / 2.0
    };
    let rmse = (gs.iter().map(|g| (g - gm).powi(2)).sum::<f64>() / n).sqrt();
    let std = (gs.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / n).sqrt();
    (mean, median, rmse, std)
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-15 * b.abs().max(1e-3),
        "{what}: {a} vs {b}"
    );
}

#[test]
fn regularity_of_clip_csvs_agrees_with_clip() {
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/cube.obj");
    let dir = TempDir::new("regularity-clip");
    let sites = dir.0.join("sites.xyz");
    let csv = dir.0.join("cells.csv");
    json(&vcvt(&[
        "sample",
        "--mesh",
        s(&cube),
        "--n",
        "400",
        "--seed",
        "3",
        "-o",
        s(&sites),
        "-q",
    ]));
    let c = json(&clip(&[
        "--mesh",
        s(&cube),
        "--sites",
        s(&sites),
        "--out",
        s(&csv),
        "-q",
    ]));
    let o = regularity(&[s(&csv), "--quiet"]);
    let r = json(&o);
    assert!(stderr(&o).is_empty(), "--quiet: {}", stderr(&o));
    assert_eq!(count(&r, "dimension"), 3);
    assert_eq!(count(&r, "cells"), count(&c, "cells"));
    assert_eq!(count(&r, "boundary_cells"), count(&c, "boundary_cells"));
    assert_eq!(count(&r, "empty_cells"), 0);
    // the same mean, up to the order of the summation; the maximum is exact
    let (gc, gr) = (float(&c, "g_mean"), float(&r, "g_mean"));
    assert!((gc - gr).abs() <= 1e-14 * gc, "clip {gc}, regularity {gr}");
    assert_eq!(float(&r, "g_max"), float(&c, "g_max"));
    assert_eq!(float(&r, "g_optimal"), g3());
    // the criteria of the rows themselves
    let rows = csv_rows(&csv);
    let gs: Vec<f64> = rows.iter().map(|r| r.4).collect();
    let (mean, median, rmse, std) = stats(&gs, g3());
    assert!((float(&r, "g_mean") - mean).abs() < 1e-14, "{r}");
    // exact up to serde_json's float parsing (not round-trip exact without `float_roundtrip`:
    // it read 0.09431910892703707 as ...708)
    assert!(
        (float(&r, "g_median") - median).abs() <= f64::EPSILON * median,
        "{r}"
    );
    assert!((float(&r, "g_rmse") - rmse).abs() < 1e-14, "{r}");
    assert!((float(&r, "g_std") - std).abs() < 1e-14, "{r}");
    let interior: Vec<f64> = rows.iter().filter(|r| r.3 == 0).map(|r| r.4).collect();
    assert_eq!(count(&r["interior"], "cells") as usize, interior.len());
    assert_eq!(
        count(&r["interior"], "cells") + count(&r, "boundary_cells"),
        count(&r, "cells")
    );
    let (imean, ..) = stats(&interior, g3());
    assert!((float(&r["interior"], "g_mean") - imean).abs() < 1e-14);
    // the histogram accounts for every cell
    let h = &r["histogram"];
    let counts: Vec<u64> = h["counts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_u64().unwrap())
        .collect();
    assert_eq!(counts.len(), 48);
    assert_eq!(
        counts.iter().sum::<u64>() + count(h, "below") + count(h, "above"),
        400
    );
    // without --quiet: the histogram on stderr, one line per bin plus a title
    let o = regularity(&[s(&csv)]);
    json(&o);
    let err = stderr(&o);
    assert!(err.contains("G of 400 non-empty cells"), "{err}");
    assert_eq!(
        err.lines().filter(|l| l.starts_with('[')).count(),
        48,
        "{err}"
    );
}

#[test]
fn regularity_detects_two_dimensions() {
    let dir = TempDir::new("regularity-2d");
    let poly = dir.file("sq.txt", "0 0\n1 0\n1 1\n0 1\n");
    let sites = dir.file("s.xy", &random_sites2(60, 0.0, 1.0));
    let csv = dir.0.join("cells.csv");
    let c = json(&clip(&[
        "--polygon",
        s(&poly),
        "--sites",
        s(&sites),
        "--out",
        s(&csv),
        "-q",
    ]));
    let r = json(&regularity(&[s(&csv), "-q"]));
    assert_eq!(count(&r, "dimension"), 2);
    assert_eq!(float(&r, "g_optimal"), g2());
    assert!((float(&r, "g_mean") - float(&c, "g_mean")).abs() <= 1e-14);
    let gs: Vec<f64> = csv_rows(&csv).iter().map(|r| r.4).collect();
    let (_, _, rmse, _) = stats(&gs, g2());
    assert!((float(&r, "g_rmse") - rmse).abs() < 1e-14);
    // --dim 3 overrides the detection: same mean, other optimum
    let r3 = json(&regularity(&[s(&csv), "-q", "--dim", "3"]));
    assert_eq!(count(&r3, "dimension"), 3);
    assert_eq!(float(&r3, "g_mean"), float(&r, "g_mean"));
    let (_, _, rmse3, _) = stats(&gs, g3());
    assert!((float(&r3, "g_rmse") - rmse3).abs() < 1e-14);
    // and the detection is said on stderr
    assert!(stderr(&regularity(&[s(&csv)])).contains("dimension 2"));
}

#[test]
fn regularity_exact_criteria_of_a_hand_written_csv() {
    let dir = TempDir::new("regularity-hand");
    let gs = [0.080, 0.082, 0.079, 0.085, f64::NAN, 0.081, 0.105];
    let boundary = [0, 1, 0, 1, 0, 0, 1];
    let mut text = String::from("index,volume,cx,cy,cz,boundary,g\n");
    for (k, (g, b)) in gs.iter().zip(boundary).enumerate() {
        let g = if g.is_nan() {
            "nan".to_string()
        } else {
            format!("{g:?}")
        };
        // an empty cell has volume 0 (a nan G on a cell with volume is refused, issue 16)
        let vol = if g == "nan" { "0" } else { "0.1" };
        text += &format!("{k},{vol},0.5,0.5,{},{b},{g}\n", 0.1 * k as f64);
    }
    let csv = dir.file("cells.csv", &text);
    let r = json(&regularity(&[s(&csv), "-q"]));
    assert_eq!(count(&r, "cells"), 7);
    assert_eq!(count(&r, "empty_cells"), 1);
    assert_eq!(count(&r, "boundary_cells"), 3);
    // cz = 0 on the first row only: 3D
    assert_eq!(count(&r, "dimension"), 3);
    let finite: Vec<f64> = gs.iter().copied().filter(|g| g.is_finite()).collect();
    let (mean, median, rmse, std) = stats(&finite, g3());
    assert_eq!(float(&r, "g_max"), 0.105);
    assert_eq!(float(&r, "g_min"), 0.079);
    close(float(&r, "g_mean"), mean, "g_mean");
    // six values: the mean of the two middle ones, 0.081 and 0.082
    assert_eq!(float(&r, "g_median"), (0.081 + 0.082) / 2.0);
    assert_eq!(median, (0.081 + 0.082) / 2.0);
    close(float(&r, "g_rmse"), rmse, "g_rmse");
    close(float(&r, "g_std"), std, "g_std");
    // g_rmse is about G_3, g_std about the mean: rmse^2 = std^2 + (mean - G_3)^2
    let (gr, gd) = (float(&r, "g_rmse"), float(&r, "g_std"));
    assert!(gr > gd, "{r}");
    assert!(
        (gr * gr - gd * gd - (mean - g3()).powi(2)).abs() < 1e-17,
        "{r}"
    );
    // interior: rows 0, 2, 5 (row 4 is empty): an odd count, the middle value
    let i = &r["interior"];
    assert_eq!(count(i, "cells"), 3);
    assert_eq!(float(i, "g_median"), 0.080);
    assert_eq!(float(i, "g_max"), 0.081);
    close(
        float(i, "g_mean"),
        (0.080 + 0.079 + 0.081) / 3.0,
        "interior g_mean",
    );
    // the histogram: 0.105 above the 3D range [0.0765, 0.1005), the other five values in
    // five different bins of width 0.0005
    let h = &r["histogram"];
    assert_eq!(count(h, "above"), 1);
    assert_eq!(count(h, "below"), 0);
    let counts: Vec<u64> = h["counts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_u64().unwrap())
        .collect();
    assert_eq!(counts.iter().filter(|&&c| c == 1).count(), 5, "{h}");
    assert_eq!(counts.iter().sum::<u64>(), 5, "{h}");

    // no interior cell: interior is null; all empty: the criteria are null
    let csv = dir.file("b.csv", "boundary,g\n1,0.08\n1,0.09\n");
    let r = json(&regularity(&[s(&csv), "-q", "--dim", "2"]));
    assert!(r["interior"].is_null(), "{r}");
    assert_eq!(float(&r, "g_mean"), (0.08 + 0.09) / 2.0);
    let csv = dir.file(
        "e.csv",
        "index,volume,cx,cy,cz,boundary,g\n0,0.0,1,1,1,0,nan\n",
    );
    let r = json(&regularity(&[s(&csv), "-q"]));
    assert_eq!(count(&r, "cells"), 1);
    assert_eq!(count(&r, "empty_cells"), 1);
    for k in ["g_max", "g_mean", "g_median", "g_rmse", "g_std", "interior"] {
        assert!(r[k].is_null(), "{k}: {r}");
    }
}

#[test]
fn regularity_malformed_csvs_exit_2_naming_file_and_line() {
    let dir = TempDir::new("regularity-bad");
    let h = "index,volume,cx,cy,cz,boundary,g\n0,1,0.5,0.5,0.5,0,0.08\n";
    let cases: [(&str, String, &[&str]); 8] = [
        (
            "nog.csv",
            "index,volume,cx,cy,cz,boundary\n0,1,0,0,0,0\n".into(),
            &[":1:", "`g`"],
        ),
        ("points.csv", "0.5 0.5 0.5\n".into(), &[":1:", "`boundary`"]),
        ("dup.csv", "g,boundary,g\n".into(), &[":1:", "twice"]),
        (
            "short.csv",
            format!("{h}1,1,0.5,0.5,0.5,0\n"),
            &[":3:", "expected 7", "found 6"],
        ),
        (
            "long.csv",
            format!("{h}\n1,1,0.5,0.5,0.5,0,0.08,9\n"),
            &[":4:", "found 8"],
        ),
        (
            "nan.csv",
            format!("{h}1,1,0.5,zero,0.5,0,0.08\n"),
            &[":3:", "cy", "'zero'"],
        ),
        (
            "flag.csv",
            format!("{h}1,1,0.5,0.5,0.5,yes,0.08\n"),
            &[":3:", "boundary", "'yes'"],
        ),
        (
            "neg.csv",
            format!("{h}1,1,0.5,0.5,0.5,1,-0.08\n"),
            &[":3:", "-0.08"],
        ),
    ];
    for (name, text, parts) in &cases {
        let f = dir.file(name, text);
        let mut want = vec![s(&f)];
        want.extend_from_slice(parts);
        bad_input(&regularity(&[s(&f)]), &want);
        // the message is `FILE:LINE: ...`
        let err = stderr(&regularity(&[s(&f)]));
        assert!(err.contains(&format!("{}:", s(&f))), "{err}");
    }
    // no cell row, an empty file, a missing file
    let f = dir.file("header.csv", "index,volume,cx,cy,cz,boundary,g\n");
    bad_input(&regularity(&[s(&f)]), &[s(&f), "no cell rows"]);
    let f = dir.file("empty.csv", "");
    bad_input(
        &regularity(&[s(&f)]),
        &[&format!("{}:1:", s(&f)), "empty file"],
    );
    bad_input(
        &regularity(&["/nonexistent/cells.csv"]),
        &["cannot read /nonexistent/cells.csv"],
    );
    // no cz column and no --dim: the dimension cannot be detected
    let f = dir.file("nocz.csv", "boundary,g\n0,0.08\n");
    bad_input(&regularity(&[s(&f)]), &[s(&f), "--dim"]);
    // usage errors
    assert_eq!(regularity(&[s(&f), "--dim", "4"]).status.code(), Some(2));
    assert_eq!(regularity(&[]).status.code(), Some(2));
}

#[test]
fn regularity_png_is_a_picture_of_the_histogram() {
    let dir = TempDir::new("regularity-png");
    // 30 cells in one bin, 10 in another, one empty.
    let (a, b) = (0.0790, 0.0860);
    let mut text = String::from("index,volume,cx,cy,cz,boundary,g\n");
    for k in 0..41 {
        let g = match k {
            0..30 => format!("{a}"),
            30..40 => format!("{b}"),
            _ => "nan".into(),
        };
        let vol = if k == 40 { "0" } else { "0.1" };
        text += &format!("{k},{vol},0.5,0.5,0.5,{},{g}\n", k % 2);
    }
    let csv = dir.file("cells.csv", &text);
    let png_path = dir.0.join("hist.png");
    let r = json(&regularity(&[s(&csv), "--png", s(&png_path), "-q"]));
    assert_eq!(count(&r, "cells"), 41);
    let bytes = std::fs::read(&png_path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert!(bytes.len() > 10_000, "{} bytes", bytes.len());
    assert_eq!(&bytes[12..16], b"IHDR");
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((width, height), (960, 600));
    // The bars are drawn in the colour map's colour of their bin's centre, 3 : 1 in area.
    let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes))
        .read_info()
        .unwrap();
    let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut rgb).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let scale = cvt_render::colormap::ColorScale::for_dim(regularity::criteria::Dim::Three);
    let centre = |g: f64| {
        let k = ((g - scale.lo) / 0.0005) as usize;
        scale.lo + (k as f64 + 0.5) * 0.0005
    };
    let pixels = |c: [u8; 3]| rgb.chunks_exact(3).filter(|p| *p == c).count();
    let (na, nb) = (
        pixels(scale.color(centre(a))),
        pixels(scale.color(centre(b))),
    );
    assert!(na > 1000 && nb > 300, "{na} {nb}");
    assert!((na as f64 / nb as f64 - 3.0).abs() < 0.3, "{na} {nb}");
    // an unwritable --png is a failure (status 1) naming the path, with no JSON
    let o = regularity(&[s(&csv), "--png", "/nonexistent/dir/h.png", "-q"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(o.stdout.is_empty());
    assert!(
        stderr(&o).contains("/nonexistent/dir/h.png"),
        "{}",
        stderr(&o)
    );
}

// ---------------------------------------------------------------------------------------------
// vcvt cvt

fn cvt(args: &[&str]) -> Output {
    let mut all = vec!["cvt"];
    all.extend_from_slice(args);
    vcvt(&all)
}

/// The keys of `vcvt cvt`'s JSON summary that the contract (`docs/vcvt-cli.md`) promises.
const CVT_KEYS: [&str; 11] = [
    "sites",
    "iterations",
    "energy",
    "optimal_energy",
    "rel_error",
    "g_max",
    "g_mean",
    "g_median",
    "g_rmse",
    "g_std",
    "seconds",
];

fn unit_square(dir: &TempDir) -> PathBuf {
    dir.file("square.txt", "# the unit square\n0 0\n1 0\n1 1\n0 1\n")
}

/// The decoded RGB pixels and the size of a PNG file, after checking its signature.
fn read_png(path: &Path) -> (Vec<[u8; 3]>, u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let px = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    (px, info.width, info.height)
}

/// Pixels of a saturated colour (not white, grey or black): the cells drawn in the colour map.
fn coloured(px: &[[u8; 3]]) -> usize {
    px.iter()
        .filter(|p| p.iter().max().unwrap() - p.iter().min().unwrap() > 100)
        .count()
}

/// The points of a points file, as rows of coordinates.
fn points_rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn cvt_polygon_square_to_the_gradient_stop() {
    let dir = TempDir::new("cvt-square");
    let square = unit_square(&dir);
    let (xy, csv, picture) = (
        dir.0.join("x.xy"),
        dir.0.join("cells.csv"),
        dir.0.join("cvt.png"),
    );
    let v = json(&cvt(&[
        "--polygon",
        s(&square),
        "--sites",
        "200",
        "--sites-out",
        s(&xy),
        "--out",
        s(&csv),
        "--png",
        s(&picture),
        "-q",
    ]));
    for k in CVT_KEYS {
        assert!(v[k].is_number(), "{k} in {v}");
    }
    assert_eq!(count(&v, "sites"), 200);
    assert_eq!(v["stop"], "gradient", "{v}");
    assert!(float(&v, "grad_rel") < 1e-10, "{v}");
    let iterations = count(&v, "iterations");
    assert!(iterations > 10 && iterations < 1000, "{v}");
    assert!(count(&v, "clips") > iterations, "{v}");
    assert_eq!(count(&v, "dimension"), 2);
    assert_eq!(
        (v["method"].as_str(), v["init"].as_str()),
        (Some("lbfgs"), Some("random"))
    );
    // E_m of eq. 3.5, m n (V/n)^((m+2)/m) G_2, computed here; rel_error is (E - E_m) / E_m
    let (e, e_m, rel) = (
        float(&v, "energy"),
        float(&v, "optimal_energy"),
        float(&v, "rel_error"),
    );
    close(
        e_m,
        2.0 * 200.0 * (1.0f64 / 200.0).powi(2) * g2(),
        "optimal_energy",
    );
    assert!(
        (rel - (e - e_m) / e_m).abs() <= 1e-15,
        "{rel} vs {}",
        (e - e_m) / e_m
    );
    assert!(rel > 0.0 && rel < 0.05, "{v}");
    // the criteria of all cells and of the interior ones, as `vcvt regularity` reports them
    let interior = &v["interior"];
    assert!(interior["g_mean"].is_number(), "{v}");
    assert_eq!(count(interior, "cells") + count(&v, "boundary_cells"), 200);
    assert!(float(interior, "g_mean") < float(&v, "g_mean"), "{v}");
    let r = json(&regularity(&[s(&csv), "-q"]));
    for k in [
        "g_max",
        "g_mean",
        "g_median",
        "g_rmse",
        "g_std",
        "boundary_cells",
    ] {
        assert_eq!(r[k], v[k], "{k}");
    }
    assert_eq!(r["interior"], v["interior"]);
    // the CSV: one row per site, areas summing to the square's
    let rows = csv_rows(&csv);
    assert_eq!(rows.len(), 200);
    assert!((rows.iter().map(|r| r.1).sum::<f64>() - 1.0).abs() < 1e-12);
    // the final sites: 200 `x y` lines in the square, each at its cell's centroid (a CVT)
    let sites = points_rows(&xy);
    assert_eq!(sites.len(), 200);
    for (p, row) in sites.iter().zip(&rows) {
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p.iter().all(|x| (0.0..=1.0).contains(x)), "{p:?}");
        let off = ((p[0] - row.2[0]).powi(2) + (p[1] - row.2[1]).powi(2)).sqrt();
        assert!(off < 1e-6, "site {p:?} is {off:e} from its centroid");
    }
    // a picture of the cells: 900 x 1000, mostly cells in the colour map's colours
    let (px, w, h) = read_png(&picture);
    assert_eq!((w, h), (900, 1000));
    assert!(coloured(&px) > 300_000, "{}", coloured(&px));
    // better than the random initial sites (--iters 0: the start of the optimisation), which
    // are those of `vcvt sample` with the same seed
    let v0 = json(&cvt(&[
        "--polygon",
        s(&square),
        "--sites",
        "200",
        "--iters",
        "0",
        "-q",
    ]));
    assert_eq!(count(&v0, "iterations"), 0);
    assert_eq!(v0["stop"], "max_iters");
    assert!(float(&v, "g_mean") < float(&v0, "g_mean"), "{v} {v0}");
    assert!(float(&v, "energy") < float(&v0, "energy"));
    assert_eq!(float(&v0, "optimal_energy"), e_m);
    let x0 = dir.0.join("x0.xy");
    let o = vcvt(&[
        "sample",
        "--polygon",
        s(&square),
        "--n",
        "200",
        "-o",
        s(&x0),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let c = json(&clip(&["--polygon", s(&square), "--sites", s(&x0), "-q"]));
    let (a, b) = (float(&c, "g_mean"), float(&v0, "g_mean"));
    assert!((a - b).abs() < 1e-12 * b, "{a} vs {b}");
}

#[test]
fn cvt_lloyd_on_the_fixture_cube() {
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/cube.obj");
    let dir = TempDir::new("cvt-cube");
    let (xyz, csv, vtu, picture) = (
        dir.0.join("x.xyz"),
        dir.0.join("cells.csv"),
        dir.0.join("cells.vtu"),
        dir.0.join("cut.png"),
    );
    let run = |iters: &str, extra: &[&str]| {
        let mut args = vec![
            "--mesh",
            s(&cube),
            "--sites",
            "100",
            "--method",
            "lloyd",
            "--iters",
            iters,
            "-q",
        ];
        args.extend_from_slice(extra);
        json(&cvt(&args))
    };
    let v = run(
        "20",
        &[
            "--out",
            s(&csv),
            "--sites-out",
            s(&xyz),
            "--vtu",
            s(&vtu),
            "--png",
            s(&picture),
        ],
    );
    let v0 = run("0", &[]);
    for k in CVT_KEYS {
        assert!(v[k].is_number(), "{k} in {v}");
    }
    assert_eq!(v["method"], "lloyd");
    assert_eq!(v["stop"], "max_iters", "{v}");
    assert_eq!(count(&v, "iterations"), 20);
    assert_eq!(
        count(&v, "clips"),
        21,
        "one clip per Lloyd step and one at the start"
    );
    assert_eq!(count(&v, "dimension"), 3);
    assert_eq!(float(&v, "domain_volume"), 1.0);
    assert!(float(&v, "energy") < float(&v0, "energy"), "{v} {v0}");
    assert!(float(&v, "g_mean") < float(&v0, "g_mean"), "{v} {v0}");
    let e_m = 3.0 * 100.0 * (1.0f64 / 100.0).powf(5.0 / 3.0) * g3();
    close(float(&v, "optimal_energy"), e_m, "optimal_energy");
    let (e, rel) = (float(&v, "energy"), float(&v, "rel_error"));
    assert!((rel - (e - e_m) / e_m).abs() <= 1e-14, "{v}");
    // the outputs: 100 rows, 100 sites `x y z` inside the cube, 100 polyhedra, a picture
    let rows = csv_rows(&csv);
    assert_eq!(rows.len(), 100);
    assert!((rows.iter().map(|r| r.1).sum::<f64>() - 1.0).abs() < 1e-12);
    assert_eq!(
        rows.iter().filter(|r| r.3 == 1).count() as u64,
        count(&v, "boundary_cells")
    );
    let sites = points_rows(&xyz);
    assert_eq!(sites.len(), 100);
    assert!(sites
        .iter()
        .all(|p| p.len() == 3 && p.iter().all(|x| (0.0..=1.0).contains(x))));
    let xml = std::fs::read_to_string(&vtu).unwrap();
    assert!(xml.contains(r#"NumberOfCells="100""#));
    let (px, w, h) = read_png(&picture);
    assert_eq!((w, h), (900, 1000));
    assert!(coloured(&px) > 100_000, "{}", coloured(&px));
    let white = px.iter().filter(|p| **p == [255, 255, 255]).count();
    assert!(white > 100_000, "background around the cut: {white}");
}

#[test]
fn cvt_bad_input_exits_2_with_a_message() {
    let dir = TempDir::new("cvt-bad");
    let square = unit_square(&dir);
    let sq = s(&square);
    let out = dir.0.join("never.csv");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["--mesh", "/nonexistent/m.obj", "--sites", "10"],
            vec!["/nonexistent/m.obj"],
        ),
        (
            vec!["--polygon", "/nonexistent/p.txt", "--sites", "10"],
            vec!["/nonexistent/p.txt"],
        ),
        (
            vec!["--polygon", sq, "--sites", "0"],
            vec!["--sites", "at least one site"],
        ),
        (
            vec!["--polygon", sq, "--sites", "ten"],
            vec!["--sites", "ten"],
        ),
        (
            vec!["--polygon", sq, "--sites", "5", "--method", "bogus"],
            vec!["bogus", "lbfgs"],
        ),
        (
            vec!["--polygon", sq, "--sites", "5", "--init", "bogus"],
            vec!["bogus", "random"],
        ),
        (
            vec![
                "--polygon",
                sq,
                "--sites",
                "5",
                "--hierarchical",
                "--method",
                "lloyd",
                "--out",
                s(&out),
            ],
            vec!["--hierarchical", "L-BFGS", "lloyd"],
        ),
        (
            vec![
                "--polygon",
                sq,
                "--sites",
                "5",
                "--hierarchical",
                "--init",
                "hammersley",
            ],
            vec!["--hierarchical", "--init random"],
        ),
        (
            vec!["--polygon", sq, "--sites", "5", "--levels", "3"],
            vec!["--hierarchical"],
        ),
        (
            vec!["--polygon", sq, "--sites", "5", "--rel-error", "-0.1"],
            vec!["--rel-error"],
        ),
        (
            vec!["--polygon", sq, "--sites", "5", "--rel-error", "nan"],
            vec!["--rel-error"],
        ),
        // no shape is the built-in ball (issue 16); two shapes are still an error
        (
            vec!["--polygon", sq, "--mesh", "m.obj", "--sites", "5"],
            vec!["--mesh", "--polygon"],
        ),
        (
            vec![
                "--polygon",
                sq,
                "--mesh",
                "fixtures/cube.obj",
                "--sites",
                "5",
            ],
            vec!["--polygon", "--mesh"],
        ),
    ];
    for (args, parts) in &cases {
        let o = cvt(args);
        bad_input(&o, parts);
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    }
    assert!(!out.exists(), "a rejected option creates no output");
    // a malformed polygon file names the file and the line
    let bad = dir.file("bad.txt", "0 0\n1 0\n1 x\n0 1\n");
    bad_input(
        &cvt(&["--polygon", s(&bad), "--sites", "5"]),
        &["bad.txt:3"],
    );
    // an unwritable output is a failure (status 1) naming the path, with no JSON
    for flag in ["--png", "--out", "--sites-out", "--vtu"] {
        let o = cvt(&[
            "--polygon",
            sq,
            "--sites",
            "5",
            flag,
            "/nonexistent/dir/f",
            "-q",
        ]);
        assert_eq!(o.status.code(), Some(1), "{flag}: {}", stderr(&o));
        assert!(o.stdout.is_empty());
        assert!(stderr(&o).contains("/nonexistent/dir/f"), "{}", stderr(&o));
    }
}

#[test]
fn cvt_is_reproducible_for_a_seed_and_stops_at_the_relative_error() {
    let dir = TempDir::new("cvt-seed");
    let square = unit_square(&dir);
    let run = |seed: &str, extra: &[&str]| {
        let mut args = vec![
            "--polygon",
            s(&square),
            "--sites",
            "100",
            "--seed",
            seed,
            "-q",
        ];
        args.extend_from_slice(extra);
        json(&cvt(&args))
    };
    let (a, b, c) = (
        run("7", &["--iters", "30"]),
        run("7", &["--iters", "30"]),
        run("8", &["--iters", "30"]),
    );
    assert_eq!(a["seed"], 7);
    assert_eq!(float(&a, "energy"), float(&b, "energy"));
    assert_eq!(a["g_mean"], b["g_mean"]);
    assert_ne!(float(&a, "energy"), float(&c, "energy"));
    // Algorithm 1: stop as soon as (E - E_m) / E_m <= e
    let r = run("7", &["--rel-error", "0.06"]);
    assert_eq!(r["stop"], "rel_error", "{r}");
    assert!(float(&r, "rel_error") <= 0.06, "{r}");
    let full = run("7", &[]);
    assert_eq!(full["stop"], "gradient", "{full}");
    assert!(count(&r, "iterations") < count(&full, "iterations"));
    // 3D: the result does not depend on the number of threads
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/cube.obj");
    let t = |threads: &str| {
        json(&cvt(&[
            "--mesh",
            s(&cube),
            "--sites",
            "60",
            "--iters",
            "8",
            "--threads",
            threads,
            "-q",
        ]))
    };
    let (t1, t2) = (t("1"), t("2"));
    assert_eq!(float(&t1, "energy"), float(&t2, "energy"));
    assert_eq!(count(&t1, "threads"), 1);
}

#[test]
fn cvt_initialisations_and_monte_carlo() {
    let dir = TempDir::new("cvt-inits");
    let square = unit_square(&dir);
    let run = |extra: &[&str]| {
        let mut a = vec!["--polygon", s(&square), "--sites", "60", "-q"];
        a.extend_from_slice(extra);
        json(&cvt(&a))
    };
    // Hammersley: exactly the count asked for, deterministic
    let h = run(&["--init", "hammersley"]);
    assert_eq!(count(&h, "sites"), 60, "{h}");
    assert_eq!(h["stop"], "gradient", "{h}");
    assert_eq!(
        float(&h, "energy"),
        float(&run(&["--init", "hammersley"]), "energy")
    );
    // lattice: the count obtained is reported beside the one requested
    let l = run(&["--init", "lattice"]);
    assert_eq!(count(&l, "sites_requested"), 60);
    let got = count(&l, "sites");
    assert!(got.abs_diff(60) <= 3, "{l}");
    // Monte Carlo from the random start: never above L-BFGS from the same start
    let lb = run(&[]);
    let mc = run(&["--method", "montecarlo", "--perturbations", "4"]);
    assert_eq!(count(&mc, "iterations"), 4, "{mc}");
    assert!(float(&mc, "energy") <= float(&lb, "energy"), "{mc} vs {lb}");
    assert!(count(&mc, "clips") > count(&lb, "clips"));
    let e_m = float(&mc, "optimal_energy");
    assert!((float(&mc, "rel_error") - (float(&mc, "energy") - e_m) / e_m).abs() < 1e-15);
}

#[test]
fn cvt_hierarchical_levels() {
    let dir = TempDir::new("cvt-hier");
    let square = unit_square(&dir);
    let v = json(&cvt(&[
        "--polygon",
        s(&square),
        "--sites",
        "300",
        "--hierarchical",
        "--levels",
        "3",
        "-q",
    ]));
    assert_eq!(count(&v, "sites"), 300, "{v}");
    let levels = v["levels"].as_array().expect("levels");
    // schedule of thesis 4.1.2: b_3 = 300, b_2 = 75, b_1 = 18, k_0 = 4
    let targets: Vec<u64> = levels.iter().map(|l| count(l, "target")).collect();
    assert_eq!(targets, [4, 18, 75, 300]);
    for l in &levels[1..] {
        assert_eq!(
            count(l, "subdivided") + count(l, "added"),
            count(l, "target")
        );
    }
    let clips: u64 = levels.iter().map(|l| count(l, "clips")).sum();
    assert_eq!(clips, count(&v, "clips"));
    assert_eq!(v["stop"], "gradient", "{v}");
    // without --levels: the cap floor(log_4 300) = 4 subdivisions
    let w = json(&cvt(&[
        "--polygon",
        s(&square),
        "--sites",
        "300",
        "--hierarchical",
        "-q",
    ]));
    assert_eq!(w["levels"].as_array().unwrap().len(), 5);
    // no levels key without --hierarchical
    let f = json(&cvt(&["--polygon", s(&square), "--sites", "50", "-q"]));
    assert!(f.get("levels").is_none());
}

// ---------------------------------------------------------------------------------------------
// implicit shapes: --implicit SPEC, --sdf-mesh FILE, --points FILE

#[test]
fn implicit_sample_clip_and_cvt() {
    let d = TempDir::new("implicit");
    let xyz = d.0.join("s.xyz");
    let o = vcvt(&[
        "sample",
        "--implicit",
        "torus(1, 0.4)",
        "-n",
        "3000",
        "-o",
        xyz.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(count(&v, "points"), 3000);
    let exact = 2.0 * std::f64::consts::PI.powi(2) * 1.0 * 0.16;
    assert!((v["volume"].as_f64().unwrap() - exact).abs() < 1e-12);
    let csv = d.0.join("c.csv");
    let o = vcvt(&[
        "clip",
        "--implicit",
        "torus(1,0.4)",
        "--sites",
        xyz.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(count(&v, "cells"), 3000);
    let vol = v["volume"].as_f64().unwrap();
    // CVT1's hulls lie inside the (convex-cell) surface: a little below the exact volume
    assert!(vol < exact && vol > 0.97 * exact, "{vol} vs {exact}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("index,volume,cx,cy,cz,boundary,g"));
    assert_eq!(text.lines().count(), 3001);
    // a CVT: energy down to near E_m, the picture written
    let png = d.0.join("t.png");
    let o = vcvt(&[
        "cvt",
        "--implicit",
        "sphere(1)",
        "--sites",
        "500",
        "--iters",
        "15",
        "--clip-method",
        "cvt2",
        "--png",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&o);
    assert_eq!(count(&v, "sites"), 500);
    let rel = v["rel_error"].as_f64().unwrap();
    assert!(rel > 0.0 && rel < 0.1, "{rel}");
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
}

/// Cells that cover too little of the shape are a failure, not a file of empty cells with
/// exit 0: 4 sites in the unit ball (every Voronoi vertex outside: CVT1 keeps nothing), and
/// an L-BFGS run that pushes its 200 sites out of the ball (their empty cells have energy 0).
#[test]
fn implicit_lost_volume_fails() {
    let d = TempDir::new("implicit-lost");
    let xyz = d.0.join("s.xyz");
    std::fs::write(&xyz, "0.1 0 0\n-0.1 0.05 0\n0 -0.1 0.05\n0 0 -0.1\n").unwrap();
    let o = vcvt(&[
        "clip",
        "--implicit",
        "sphere(1)",
        "--sites",
        xyz.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("sphere(1)") && e.contains("% of the shape's volume"),
        "{e}"
    );
    let o = vcvt(&[
        "cvt",
        "--implicit",
        "sphere(1)",
        "--sites",
        "200",
        "--seed",
        "1",
    ]);
    if !o.status.success() {
        let e = stderr(&o);
        assert!(e.contains("% of the shape's volume"), "{e}");
    } else {
        let v = json(&o);
        assert_eq!(v["empty_cells"].as_u64(), Some(0), "{v}");
    }
}

#[test]
fn implicit_bad_specs_are_bad_input() {
    for (spec, needle) in [
        ("sphre(1)", "unknown shape"),
        ("box(1,2)", "3 arguments"),
        ("torus(0.3,1)", "torus"),
        ("sphere(-1)", "sphere"),
        ("sphere(1) trailing", "column"),
    ] {
        let o = vcvt(&["sample", "--implicit", spec, "-n", "10"]);
        assert_eq!(o.status.code(), Some(2), "{spec}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(needle) && e.contains(spec), "{spec}: {e}");
    }
    // two shapes at once: clap's group refuses, status 2
    let o = vcvt(&[
        "sample",
        "--implicit",
        "sphere(1)",
        "--polygon",
        "x",
        "-n",
        "3",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn sdf_mesh_and_points_shapes() {
    let d = TempDir::new("sdf");
    // the fixture cube [0,1]^3 as a signed distance
    let cube = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/cube.obj"
    ));
    let xyz = d.0.join("s.xyz");
    let o = vcvt(&[
        "sample",
        "--sdf-mesh",
        cube.to_str().unwrap(),
        "-n",
        "800",
        "-o",
        xyz.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = vcvt(&[
        "clip",
        "--sdf-mesh",
        cube.to_str().unwrap(),
        "--sites",
        xyz.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&o);
    let vol = v["volume"].as_f64().unwrap();
    assert!(vol > 0.9 && vol <= 1.0 + 1e-9, "{vol}");
    // an oriented point cloud on the unit sphere (outward normals), as .xyz
    let mut text = String::new();
    let k = 2000;
    for i in 0..k {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / k as f64;
        let phi = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let r = (1.0 - z * z).sqrt();
        let (x, y) = (r * phi.cos(), r * phi.sin());
        text += &format!("{x} {y} {z} {x} {y} {z}\n");
    }
    let cloud = d.file("cloud.xyz", &text);
    let o = vcvt(&["sample", "--points", cloud.to_str().unwrap(), "-n", "500"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // issue 21: both reconstructions clip the cloud's ball (volume 4.19 for r = 1); the JSON
    // line carries the reconstruction's seconds; Poisson (the default) at depth 6
    let sites = d.0.join("sites.xyz");
    let o = vcvt(&[
        "sample",
        "--implicit",
        "sphere(0.9)",
        "-n",
        "300",
        "-o",
        sites.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for how in [
        &["--poisson-depth", "6"][..],
        &["--reconstruct", "imls"][..],
    ] {
        let mut a = vec!["clip", "--points", cloud.to_str().unwrap()];
        a.extend_from_slice(how);
        a.extend_from_slice(&["--sites", sites.to_str().unwrap()]);
        let o = vcvt(&a);
        assert!(o.status.success(), "{how:?}: {}", stderr(&o));
        let v = json(&o);
        let vol = v["volume"].as_f64().unwrap();
        // CVT1's hull of the inside vertices and crossings loses some volume at 300 cells
        assert!(vol > 3.9 && vol < 4.25, "{how:?}: volume {vol}");
        assert!(
            v["reconstruct_seconds"].as_f64().unwrap() > 0.0,
            "{how:?}: {v}"
        );
    }
    // bad Poisson options: the depth's range, a depth for IMLS
    for (bad, needle) in [
        (&["--poisson-depth", "11"][..], "depth 11"),
        (
            &["--reconstruct", "imls", "--poisson-depth", "6"][..],
            "--poisson-depth",
        ),
    ] {
        let mut a = vec!["sample", "--points", cloud.to_str().unwrap(), "-n", "5"];
        a.extend_from_slice(bad);
        let o = vcvt(&a);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        let e = stderr(&o);
        assert!(e.contains(needle), "{bad:?}: {e}");
    }
    // a zero normal is refused by Poisson with the file and the point
    let zero = d.file("zero.xyz", &(text.clone() + "0 0 1 0 0 0\n"));
    let o = vcvt(&["sample", "--points", zero.to_str().unwrap(), "-n", "5"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("zero.xyz") && e.contains("normal 2000"), "{e}");
    // a malformed cloud names the file and the line
    let bad = d.file("bad.xyz", "0 0 0 0 0 1\n1 2 x 0 0 1\n");
    let o = vcvt(&["sample", "--points", bad.to_str().unwrap(), "-n", "5"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("bad.xyz") && e.contains('2'), "{e}");
}

// ---------------------------------------------------------------------------------------------
// issue 16: scale, size, progress, small holes, first contact

/// The unit cube's OBJ with every coordinate multiplied by `scale`.
fn cube_obj_scaled(scale: f64) -> String {
    cube_obj(false, false)
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(xyz) => {
                let c: Vec<String> = xyz
                    .split_whitespace()
                    .map(|x| format!("{:?}", x.parse::<f64>().unwrap() * scale))
                    .collect();
                format!("v {}\n", c.join(" "))
            }
            None => format!("{l}\n"),
        })
        .collect()
}

/// Class 3: `vcvt cvt`'s default stop rule is dimensionless. The cube and the same cube scaled
/// by 1e-3 and 1e3 take the same iterations to the same Gmean (up to rounding) and stop by
/// the gradient; the thesis's rule (`--grad-rule thesis`) stops the small cube far earlier.
#[test]
fn cvt_stop_rule_is_the_same_at_every_scale() {
    let dir = TempDir::new("cvt-scale");
    let run = |scale: f64, extra: &[&str]| {
        let mesh = dir.file(&format!("cube-{scale}.obj"), &cube_obj_scaled(scale));
        let mut args = vec!["--mesh", s(&mesh), "--n", "40", "-q"];
        args.extend_from_slice(extra);
        json(&cvt(&args))
    };
    let base = run(1.0, &[]);
    assert_eq!(base["stop"], "gradient", "{base}");
    assert_eq!(base["grad_rule"], "scaled", "{base}");
    assert!(float(&base, "grad_scaled") < 1e-7, "{base}");
    let iters = count(&base, "iterations");
    assert!(iters > 10, "{base}");
    for scale in [1e-3, 1e3] {
        let v = run(scale, &[]);
        assert_eq!(count(&v, "iterations"), iters, "x{scale}: {v} vs {base}");
        assert_eq!(v["stop"], "gradient", "{v}");
        let (g, g0) = (float(&v, "g_mean"), float(&base, "g_mean"));
        assert!((g - g0).abs() < 1e-9 * g0, "x{scale}: {g} vs {g0}");
        let (r, r0) = (float(&v, "rel_error"), float(&base, "rel_error"));
        assert!((r - r0).abs() < 1e-7 * r0, "x{scale}: {r} vs {r0}");
    }
    let small = run(1e-3, &["--grad-rule", "thesis"]);
    let large = run(1e3, &["--grad-rule", "thesis"]);
    assert_eq!(small["grad_rule"], "thesis");
    assert!(
        count(&small, "iterations") + 10 < count(&large, "iterations"),
        "{small} vs {large}"
    );
}

/// Class 4: a size no machine holds is refused at once (exit 2) with the estimate and the
/// memory available, for a count (`cvt`, `sample`).
#[test]
fn absurd_sizes_are_refused_with_the_estimate() {
    let dir = TempDir::new("size");
    let mesh = dir.file("cube.obj", &cube_obj(false, false));
    let t0 = std::time::Instant::now();
    let o = cvt(&["--mesh", s(&mesh), "--sites", "1e12"]);
    bad_input(
        &o,
        &["1000000000000 sites need about", "of memory", "available"],
    );
    let o = cvt(&["--n", "1e12"]);
    bad_input(&o, &["1000000000000 sites need about"]);
    let o = vcvt(&["sample", "--mesh", s(&mesh), "--n", "1e12"]);
    bad_input(&o, &["1000000000000 points need about"]);
    assert!(t0.elapsed().as_secs_f64() < 10.0, "{:?}", t0.elapsed());
    // a count in exponent form that is not whole is not a count
    let o = cvt(&["--mesh", s(&mesh), "--sites", "1.5e0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// Class 4: progress lines on stderr when stderr is a pipe (the spinner only draws on a
/// terminal), at the interval of `VCVT_PROGRESS_INTERVAL`; stdout stays the JSON line alone,
/// and `--quiet` silences them.
#[test]
fn progress_lines_when_stderr_is_a_pipe() {
    let dir = TempDir::new("progress");
    let square = unit_square(&dir);
    let run = |quiet: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_vcvt"));
        c.args(["cvt", "--polygon", s(&square), "--n", "400"])
            .env("VCVT_PROGRESS_INTERVAL", "0.02");
        if quiet {
            c.arg("--quiet");
        }
        c.output().unwrap()
    };
    let o = run(false);
    let v = json(&o);
    let err = stderr(&o);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("vcvt cvt: ") && l.contains("iteration"))
        .collect();
    assert!(
        lines.len() >= 2
            && lines
                .iter()
                .all(|l| l.ends_with(" s") && l.contains("Gmean")),
        "{err}"
    );
    assert!(count(&v, "iterations") > 0);
    let o = run(true);
    json(&o);
    assert!(!stderr(&o).contains("vcvt cvt: "), "{}", stderr(&o));
}

/// Class 5: an infinite G in a cells CSV is an error naming the line; a huge finite G is a
/// number in the JSON, not null.
#[test]
fn regularity_refuses_infinite_g_and_prints_huge_ones() {
    let dir = TempDir::new("reg-inf");
    let h = "index,volume,cx,cy,cz,boundary,g\n";
    let bad = dir.file(
        "inf.csv",
        &format!("{h}0,0.5,0,0,1,0,0.08\n1,0.5,0,0,1,1,inf\n"),
    );
    bad_input(&regularity(&[s(&bad)]), &["inf.csv:3:", "infinite"]);
    let nan = dir.file("nan.csv", &format!("{h}0,0.5,0,0,1,0,nan\n"));
    bad_input(&regularity(&[s(&nan)]), &["nan.csv:2:", "nan"]);
    let huge = dir.file(
        "huge.csv",
        &format!("{h}0,0.5,0,0,1,0,0.08\n1,0.5,0,0,1,1,1e308\n2,0.5,0,0,1,1,1e308\n"),
    );
    let v = json(&regularity(&[s(&huge), "-q"]));
    assert_eq!(float(&v, "g_max"), 1e308, "{v}");
    for k in ["g_mean", "g_median", "g_rmse", "g_std"] {
        assert!(v[k].is_number(), "{k} in {v}");
    }
    assert_eq!(count(&v, "empty_cells"), 0, "{v}");
}

/// Class 5: implicit-only options with a mesh or a polygon, and Monte Carlo rounds that would
/// not run, are refused (exit 2), not ignored.
#[test]
fn ignored_options_are_refused() {
    let dir = TempDir::new("refuse");
    let mesh = dir.file("cube.obj", &cube_obj(false, false));
    let square = unit_square(&dir);
    let sites = dir.file("s.xyz", "0.2 0.2 0.2\n0.7 0.7 0.7\n");
    bad_input(
        &cvt(&["--mesh", s(&mesh), "--n", "10", "--features"]),
        &["--features", "implicit", "--mesh"],
    );
    bad_input(
        &cvt(&[
            "--polygon",
            s(&square),
            "--n",
            "10",
            "--clip-method",
            "cvt2",
        ]),
        &["--clip-method", "--polygon"],
    );
    bad_input(
        &vcvt(&[
            "clip",
            "--mesh",
            s(&mesh),
            "--sites",
            s(&sites),
            "--clip-method",
            "cvt1",
        ]),
        &["--clip-method", "--mesh"],
    );
    bad_input(
        &vcvt(&[
            "sample",
            "--mesh",
            s(&mesh),
            "--n",
            "3",
            "--root",
            "hermite",
        ]),
        &["--root"],
    );
    bad_input(
        &cvt(&[
            "--polygon",
            s(&square),
            "--n",
            "10",
            "--method",
            "montecarlo",
            "--perturbations",
            "0",
        ]),
        &["--perturbations 0", "at least 1"],
    );
    bad_input(
        &cvt(&["--polygon", s(&square), "--n", "10", "--perturbations", "5"]),
        &["--perturbations 5", "montecarlo"],
    );
}

/// Class 5: a reader that closes stdout early (`vcvt sample ... | head -1`) ends the command
/// with status 0 and no error message.
#[test]
fn a_closed_stdout_is_not_an_error() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    let dir = TempDir::new("pipe");
    let mesh = dir.file("cube.obj", &cube_obj(false, false));
    let mut child = Command::new(env!("CARGO_BIN_EXE_vcvt"))
        .args(["sample", "--mesh", s(&mesh), "--n", "300000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert_eq!(first.split_whitespace().count(), 3, "{first}");
    // the reader is gone (dropped above)
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("error"), "{}", stderr(&o));
}

/// Class 5: the text histogram of random cells says how many fall outside the fixed bins.
#[test]
fn histogram_counts_the_cells_outside_its_range() {
    let dir = TempDir::new("hist-over");
    let mesh = dir.file("cube.obj", &cube_obj(false, false));
    let sites = dir.0.join("s.xyz");
    let csv = dir.0.join("c.csv");
    json(&vcvt(&[
        "sample",
        "--mesh",
        s(&mesh),
        "--n",
        "500",
        "-o",
        s(&sites),
        "-q",
    ]));
    json(&vcvt(&[
        "clip",
        "--mesh",
        s(&mesh),
        "--sites",
        s(&sites),
        "--out",
        s(&csv),
        "-q",
    ]));
    let o = regularity(&[s(&csv)]);
    let v = json(&o);
    let above = v["histogram"]["above"].as_u64().unwrap();
    assert!(above > 0, "{v}");
    let err = stderr(&o);
    let line = err
        .lines()
        .find(|l| l.trim_start().starts_with(">="))
        .unwrap();
    assert!(
        line.contains(&format!(" {above} "))
            && line.contains("% of the cells, outside the fixed bins"),
        "{err}"
    );
}

/// Class 6: `vcvt cvt` without a shape runs a CVT of the built-in ball, writes `cvt.png` in
/// the current directory and prints the criteria; `--n` is `--sites`; every subcommand's help
/// has a worked example.
#[test]
fn cvt_without_a_shape_runs_the_builtin_ball() {
    let dir = TempDir::new("first");
    let o = Command::new(env!("CARGO_BIN_EXE_vcvt"))
        .args(["cvt", "--n", "30", "--iters", "5"])
        .current_dir(&dir.0)
        .output()
        .unwrap();
    let v = json(&o);
    assert_eq!(count(&v, "sites"), 30);
    assert_eq!(count(&v, "dimension"), 3);
    assert!(v["g_mean"].is_number() && v["g_max"].is_number(), "{v}");
    let vol = float(&v, "domain_volume");
    assert!(vol > 4.0 && vol < 4.19, "{v}");
    assert!(stderr(&o).contains("built-in unit ball"), "{}", stderr(&o));
    let (px, w, h) = read_png(&dir.0.join("cvt.png"));
    assert!(w > 100 && h > 100 && coloured(&px) > 1000);
    for cmd in ["delaunay", "sample", "clip", "regularity", "cvt"] {
        let o = vcvt(&[cmd, "--help"]);
        assert_eq!(o.status.code(), Some(0));
        assert!(stdout(&o).contains("Example"), "{cmd}: {}", stdout(&o));
    }
}

// ---------------------------------------------------------------------------------------------
// issue 16: self-intersecting meshes, where mesh errors point, long input in messages

/// `fixtures/cube.obj`: 8 `v` lines (2-9) after a comment, then 12 `f` lines (10-21).
const FIXTURE_CUBE: &str = include_str!("../../../fixtures/cube.obj");

/// `n^3` sites on a grid inside the unit cube.
fn grid_sites(n: usize) -> String {
    let mut s = String::new();
    for i in 0..n * n * n {
        let c = |k: usize| (k as f64 + 0.5) / n as f64 * 0.9 + 0.05;
        s += &format!("{} {} {}\n", c(i % n), c(i / n % n), c(i / n / n));
    }
    s
}

#[test]
fn self_intersecting_mesh_is_refused_naming_two_triangles_and_the_route() {
    let dir = TempDir::new("self-intersecting");
    // vertex 8 (1, 1, 1) pushed through the bottom face: closed, manifold, oriented
    let pushed = dir.file(
        "pushed.obj",
        &FIXTURE_CUBE.replace("v 1 1 1\n", "v 0.6 0.7 -0.5\n"),
    );
    let one = dir.file("one.xyz", "0.5 0.5 0.5\n");
    let two = dir.file("two.xyz", "0.3 0.5 0.5\n0.7 0.5 0.5\n");
    let many = dir.file("many.xyz", &grid_sites(4));
    let out = dir.0.join("cells.csv");
    let p = s(&pushed);
    let runs: Vec<Vec<&str>> = vec![
        vec!["clip", "--mesh", p, "--sites", s(&one), "--out", s(&out)],
        vec!["clip", "--mesh", p, "--sites", s(&two), "--out", s(&out)],
        vec!["clip", "--mesh", p, "--sites", s(&many), "--out", s(&out)],
        vec!["cvt", "--mesh", p, "--sites", "2", "--out", s(&out)],
        vec!["sample", "--mesh", p, "--n", "5"],
    ];
    for args in &runs {
        let o = vcvt(args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(stdout(&o).is_empty(), "{args:?}");
        assert!(!out.exists(), "{args:?}: no cells written");
        for w in [
            "pushed.obj: the surface intersects itself: triangles 3 and 9 intersect (faces at lines 13 and 19)",
            "numbered from 0",
            "--sdf-mesh FILE",
        ] {
            assert!(err.contains(w), "{args:?}: {w:?} not in {err}");
        }
        assert!(!err.contains("closed"), "{args:?}: {err}");
    }
    // the route it names: the winding number of the same file
    let o = vcvt(&["clip", "--sdf-mesh", p, "--sites", s(&many), "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(json(&o)["volume"].as_f64().unwrap() > 0.0);
}

#[test]
fn mesh_topology_errors_count_obj_vertices_from_1_and_give_the_line() {
    let dir = TempDir::new("topology-lines");
    let lines: Vec<&str> = FIXTURE_CUBE.lines().collect();
    let open = dir.file("open.obj", &lines[..20].join("\n"));
    let mut flip = lines.clone();
    flip[9] = "f 1 7 5";
    let flip = dir.file("flip.obj", &flip.join("\n"));
    let mut nm = lines.clone();
    nm.push("f 1 5 6");
    let nm = dir.file("nm.obj", &nm.join("\n"));
    for (path, words) in [
        (
            &open,
            [
                "not closed",
                "between vertices 5-7, 8-5, 7-8 (numbered from 1 as in the file)",
            ],
        ),
        (
            &flip,
            [
                "inconsistent orientation",
                "between vertices 5-1, 1-7, 7-5 (numbered from 1",
            ],
        ),
        (
            &nm,
            [
                "non-manifold",
                "between vertices 1-5, 1-6, 5-6 (numbered from 1",
            ],
        ),
    ] {
        let o = vcvt(&["sample", "--mesh", s(path), "--n", "5"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        for w in words.iter().chain(&["the first is in the face at line 10"]) {
            assert!(err.contains(w), "{w:?} not in {err}");
        }
    }
}

#[test]
fn ply_count_beyond_the_file_is_reported_as_the_count() {
    let dir = TempDir::new("ply-count");
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
    let corners: Vec<[f32; 3]> = (0..8)
        .map(|k| [(k & 1) as f32, (k >> 1 & 1) as f32, (k >> 2 & 1) as f32])
        .collect();
    for c in &corners {
        for x in c {
            b.extend_from_slice(&x.to_le_bytes());
        }
    }
    for f in FIXTURE_CUBE.lines().filter(|l| l.starts_with("f ")) {
        b.push(3);
        for i in f[2..].split(' ') {
            b.extend_from_slice(&(i.parse::<i32>().unwrap() - 1).to_le_bytes());
        }
    }
    let path = dir.0.join("count.ply");
    std::fs::write(&path, &b).unwrap();
    let o = vcvt(&["sample", "--mesh", s(&path), "--n", "5"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("count.ply:3: element vertex declares 4000000000 instances, but the body has room for at most"),
        "{err}"
    );
    assert!(!err.contains("coordinate"), "{err}");
}

#[test]
fn a_long_implicit_spec_is_shortened_in_the_message() {
    let spec = format!("sphere({})", vec!["1"; 7000].join(","));
    let o = vcvt(&["sample", "--implicit", &spec, "--n", "5"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{}", &err[..err.len().min(300)]);
    assert!(err.len() < 400, "{} bytes: {}", err.len(), &err[..300]);
    assert!(
        err.contains(&format!("... ({} characters)", spec.len())),
        "{err}"
    );
    assert!(err.contains("sphere takes 1 arguments, got 7000"), "{err}");
}

/// The rows of a `--trace` file after checking its header.
fn trace_rows(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("iteration,clips,seconds,energy,g_mean,grad_rel")
    );
    lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn cvt_trace_and_target_gmean() {
    let dir = TempDir::new("cvt-trace");
    let square = unit_square(&dir);
    let trace = dir.0.join("trace.csv");
    let full = json(&cvt(&[
        "--polygon",
        s(&square),
        "--sites",
        "200",
        "--trace",
        s(&trace),
        "-q",
    ]));
    let rows = trace_rows(&trace);
    // one line per iteration, the initial sites' evaluation first
    assert_eq!(rows.len() as u64, count(&full, "iterations") + 1, "{full}");
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 6);
        assert_eq!(r[0], k as f64);
    }
    for w in rows.windows(2) {
        assert!(w[1][1] > w[0][1] && w[1][2] >= w[0][2], "{w:?}");
    }
    // the last line is the reported result (to serde_json's parsing, which may miss an ulp)
    let last = rows.last().unwrap();
    assert_eq!(last[1] as u64, count(&full, "clips"));
    for (k, key) in [(3, "energy"), (4, "g_mean"), (5, "grad_rel")] {
        let want = float(&full, key);
        assert!(
            (last[k] - want).abs() <= 1e-14 * want.abs(),
            "{key}: {last:?} {full}"
        );
    }

    // a Gmean the run passes on its way: it stops at the first iterate that meets it
    let target = 0.5 * (rows[0][4] + float(&full, "g_mean"));
    let t = target.to_string();
    let early = json(&cvt(&[
        "--polygon",
        s(&square),
        "--sites",
        "200",
        "--target-gmean",
        &t,
        "-q",
    ]));
    assert_eq!(early["stop"], "target_gmean", "{early}");
    assert!(float(&early, "g_mean") <= target, "{early}");
    let first = rows.iter().position(|r| r[4] <= target).unwrap();
    assert_eq!(count(&early, "iterations"), first as u64, "{early}");

    for bad in ["0", "-1", "nan", "x"] {
        let o = cvt(&["--polygon", s(&square), "--target-gmean", bad, "-q"]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        assert!(stderr(&o).contains("--target-gmean"), "{}", stderr(&o));
    }
    let o = cvt(&[
        "--polygon",
        s(&square),
        "--hierarchical",
        "--target-gmean",
        "0.08",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let nowhere = dir.0.join("no/such/dir/trace.csv");
    let o = cvt(&["--polygon", s(&square), "--trace", s(&nowhere), "-q"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("trace.csv"), "{}", stderr(&o));
}
