//! The reader targets: each writes the input to a per-thread scratch file (the readers that
//! take a path are run as the command line runs them) or passes the bytes, and accepts any
//! `Ok` and any typed `Err`.

use crate::{class_of, Target, Verdict};
use implicit_clip::{AnalyticShape as _, Implicit as _};
use std::fmt::Display;
use std::path::{Path, PathBuf};

thread_local! {
    /// This thread's scratch folder (the engine runs each target on its own thread).
    static SCRATCH: PathBuf = {
        let id = format!("{:?}", std::thread::current().id());
        let id: String = id.chars().filter(char::is_ascii_digit).collect();
        // Memory-backed where there is one: the readers run as on a file, at memory speed.
        let shm = Path::new("/dev/shm");
        let base = if shm.is_dir() { shm.to_path_buf() } else { std::env::temp_dir() };
        let dir = base.join(format!("vcvt-fuzz-{}-{id}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        dir
    };
}

/// Writes `bytes` to this thread's scratch file `in.EXT` and returns its path.
fn scratch(ext: &str, bytes: &[u8]) -> PathBuf {
    let path = SCRATCH.with(|d| d.join(format!("in.{ext}")));
    if let Err(e) = std::fs::write(&path, bytes) {
        // Not the reader's fault; the engine reports it as a failure so it is seen.
        panic!("cannot write the scratch file {}: {e}", path.display());
    }
    path
}

/// The verdict of a reader's result: the error's class (path removed) or `ok`.
fn verdict<T, E: Display>(r: Result<T, E>, path: &Path) -> Verdict {
    match r {
        Ok(_) => Verdict::Pass("ok".into()),
        Err(e) => {
            let msg = e.to_string().replace(&path.display().to_string(), "F");
            Verdict::Pass(class_of(&msg))
        }
    }
}

/// A mesh reader through `mesh_io::load_validated` (reading, then validation).
fn mesh(ext: &str, bytes: &[u8]) -> Verdict {
    let path = scratch(ext, bytes);
    verdict(mesh_io::load_validated(&path), &path)
}

fn obj(bytes: &[u8]) -> Verdict {
    mesh("obj", bytes)
}

fn off(bytes: &[u8]) -> Verdict {
    mesh("off", bytes)
}

fn ply(bytes: &[u8]) -> Verdict {
    let path = scratch("ply", bytes);
    let props = mesh_io::ply::read_vertex_properties(&path, bytes, &["x", "z"]);
    if let Verdict::Fail(f) = verdict(props, &path) {
        return Verdict::Fail(f);
    }
    verdict(mesh_io::load_validated(&path), &path)
}

/// glTF: `.glb` when the input starts with the binary magic, else `.gltf`.
fn gltf(bytes: &[u8]) -> Verdict {
    mesh(
        if bytes.starts_with(b"glTF") {
            "glb"
        } else {
            "gltf"
        },
        bytes,
    )
}

/// `vcvt`'s points files, read as 3D and as 2D points.
fn xyz(bytes: &[u8]) -> Verdict {
    let path = scratch("xyz", bytes);
    let three = verdict(mesh_io::xyz::read_points3(&path), &path);
    let _ = mesh_io::xyz::read_points2(&path);
    three
}

/// `implicit-clip`'s oriented point clouds (`--points`), as `.xyz` and as `.ply`.
fn points(bytes: &[u8]) -> Verdict {
    let path = Path::new("in.xyz");
    let v = verdict(implicit_clip::points::parse_xyz(path, bytes), path);
    let _ = implicit_clip::points::parse_ply(Path::new("in.ply"), bytes);
    v
}

/// `vcvt`'s polygon files (`--polygon`) through `Polygon::load` (reading and validation).
fn polygon(bytes: &[u8]) -> Verdict {
    let path = scratch("poly", bytes);
    verdict(voronoi_clip::clip2::Polygon::load(&path), &path)
}

/// `vcvt regularity`'s per-cell CSV.
fn cells(bytes: &[u8]) -> Verdict {
    let path = Path::new("in.csv");
    verdict(mesh_io::cells_csv::parse_cells_csv(bytes, "in.csv"), path)
}

/// The `--implicit SPEC` parser (the bytes as UTF-8, invalid sequences replaced).
fn spec(bytes: &[u8]) -> Verdict {
    let text = String::from_utf8_lossy(bytes);
    let shape = implicit_clip::parse(&text);
    if let Ok(s) = &shape {
        // The parsed shape is used as the clipper uses it: none of these may panic.
        let (lo, hi) = s.bbox();
        for p in [glam::DVec3::ZERO, lo, hi, (lo + hi) / 2.0] {
            let _ = (s.value(p), s.gradient(p));
        }
        let _ = s.exact_volume();
    }
    verdict(shape, Path::new("\0"))
}

const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "0.5",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "4294967296",
    "4294967295",
    "2147483648",
    "-2147483649",
    "18446744073709551616",
    "9007199254740993",
    "1.7976931348623157e308",
    "4.9e-324",
    "1e400",
    "0x10",
    "+",
    "-",
];

const OBJ_DICT: &[&str] = &[
    "v ",
    "vn ",
    "vt ",
    "f ",
    "o ",
    "g ",
    "s off",
    "mtllib x.mtl",
    "usemtl m",
    "l ",
    "#",
    "/",
    "//",
    "\\\n",
    "\n",
    "\r\n",
    " ",
    "1/1/1 ",
    "-1 ",
    "0 ",
];
const OFF_DICT: &[&str] = &[
    "OFF", "COFF", "NOFF", "CNOFF", "STOFF", "4OFF", "nOFF", "#", "\n", " ", "3 ", "4 ", "0 ",
    "8 12 0", "1 1 1",
];
const PLY_DICT: &[&str] = &[
    "ply\n",
    "format ascii 1.0\n",
    "format binary_little_endian 1.0\n",
    "format binary_big_endian 1.0\n",
    "element vertex ",
    "element face ",
    "element edge ",
    "property float x\n",
    "property double y\n",
    "property uchar z\n",
    "property int nx\n",
    "property list uchar int vertex_indices\n",
    "property list uint uint vertex_index\n",
    "property list int int vertex_indices\n",
    "comment ",
    "obj_info ",
    "end_header\n",
    "\r\n",
    "char",
    "short",
    "ushort",
    "uint8",
    "int32",
    "float64",
];
const GLTF_DICT: &[&str] = &[
    "\"asset\"",
    "\"scene\"",
    "\"scenes\"",
    "\"nodes\"",
    "\"mesh\"",
    "\"meshes\"",
    "\"children\"",
    "\"primitives\"",
    "\"attributes\"",
    "\"POSITION\"",
    "\"indices\"",
    "\"mode\"",
    "\"buffers\"",
    "\"bufferViews\"",
    "\"accessors\"",
    "\"byteLength\"",
    "\"byteOffset\"",
    "\"byteStride\"",
    "\"count\"",
    "\"componentType\"",
    "\"type\"",
    "\"VEC3\"",
    "\"SCALAR\"",
    "\"matrix\"",
    "\"translation\"",
    "\"rotation\"",
    "\"scale\"",
    "\"uri\"",
    "\"sparse\"",
    "5126",
    "5123",
    "5125",
    "5121",
    "5120",
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "null",
    "true",
    "\"a.bin\"",
    "\"data:application/octet-stream;base64,AAAA\"",
    "glTF",
    "JSON",
    "BIN\0",
];
const XYZ_DICT: &[&str] = &[
    "#",
    "\n",
    "\r\n",
    " ",
    "\t",
    "\u{feff}",
    "0 0 0\n",
    "1 2 3 4 5 6\n",
];
const POLY_DICT: &[&str] = &["#", "\n", " ", "0 0\n", "1 0\n", "0 1\n", "1 1\n"];
const CELLS_DICT: &[&str] = &[
    "index,volume,cx,cy,cz,boundary,g\n",
    "index,volume,cx,cy,boundary,g\n",
    ",",
    "\n",
    "\r\n",
    "true",
    "false",
    "0",
    "1",
    "\"",
    "extra",
    "g",
    "volume",
];
const SPEC_DICT: &[&str] = &[
    "sphere",
    "torus",
    "box",
    "capsule",
    "gyroid",
    "union",
    "intersection",
    "difference",
    "translate",
    "scale",
    "r=",
    "R=",
    "(",
    ")",
    ",",
    "=",
    " ",
    "1",
    "0.5",
    "-",
    "e",
    "[",
    "]",
];

/// The reader targets.
pub fn targets() -> Vec<Target> {
    let t = |name, about, run, dict| Target {
        name,
        about,
        run,
        dict,
        describe: None,
    };
    vec![
        t(
            "obj",
            "mesh_io::load_validated on .obj",
            obj as fn(&[u8]) -> Verdict,
            OBJ_DICT,
        ),
        t("off", "mesh_io::load_validated on .off", off, OFF_DICT),
        t(
            "ply",
            "mesh::ply::read_vertex_properties and load_validated on .ply",
            ply,
            PLY_DICT,
        ),
        t(
            "gltf",
            "mesh_io::load_validated on .gltf / .glb",
            gltf,
            GLTF_DICT,
        ),
        t(
            "xyz",
            "vcvt's points files (io::read_points3, read_points2)",
            xyz,
            XYZ_DICT,
        ),
        t(
            "points",
            "implicit_clip::points::parse_xyz and parse_ply (oriented clouds)",
            points,
            PLY_DICT,
        ),
        t(
            "polygon",
            "voronoi_clip::clip2::Polygon::load (polygon files)",
            polygon,
            POLY_DICT,
        ),
        t(
            "cells",
            "vcvt's cells CSV (cells::parse_cells_csv)",
            cells,
            CELLS_DICT,
        ),
        t(
            "spec",
            "implicit_clip::parse (--implicit SPEC)",
            spec,
            SPEC_DICT,
        ),
    ]
}

/// Interesting numbers the mutator puts in place of a number.
pub fn interesting_numbers() -> &'static [&'static str] {
    NUMBERS
}
