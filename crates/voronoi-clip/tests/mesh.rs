//! Tests of `voronoi_clip::mesh`: generated shapes, loaders, validation, exact inside tests,
//! sampling, self-intersections, and the shared real meshes.

use glam::DVec3;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;
use voronoi_clip::mesh::{
    check_self_intersections, load, load_validated, load_validated_with, sample_inside,
    self_intersections, validate, validate_with, Checks, Inside, MeshError, MeshReport, Origin,
    TriMesh,
};

// ---------------------------------------------------------------------------------------------
// helpers

/// A fresh directory under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let k = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("vc-mesh-{}-{k}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
    fn file(&self, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// The validation's checks without the self-intersection test.
fn no_si() -> Checks {
    Checks {
        self_intersections: false,
    }
}

fn ok(mesh: TriMesh) -> (TriMesh, MeshReport) {
    match validate(mesh) {
        Ok(r) => r,
        Err(e) => panic!("expected a valid mesh: {e}"),
    }
}

/// Deterministic uniform numbers in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn point(&mut self, lo: DVec3, hi: DVec3) -> DVec3 {
        lo + (hi - lo) * v(self.next(), self.next(), self.next())
    }
}

/// The half-open box rule of `Inside::contains` for an axis-aligned box.
fn in_half_open(p: DVec3, lo: DVec3, hi: DVec3) -> bool {
    lo.x < p.x && p.x <= hi.x && lo.y < p.y && p.y <= hi.y && lo.z < p.z && p.z <= hi.z
}

const CUBE_LO: DVec3 = DVec3::new(-1.0, 0.5, 2.0);
const CUBE_HI: DVec3 = DVec3::new(3.0, 2.0, 2.25);

// ---------------------------------------------------------------------------------------------
// generated shapes

#[test]
fn cube_is_valid_with_exact_volume_area_bbox() {
    let cube = TriMesh::cube(CUBE_LO, CUBE_HI);
    assert_eq!(cube.vertices.len(), 8);
    assert_eq!(cube.triangles.len(), 12);
    assert_eq!(cube.bbox(), (CUBE_LO, CUBE_HI));
    let d = CUBE_HI - CUBE_LO;
    assert_eq!(cube.volume(), d.x * d.y * d.z);
    assert_eq!(cube.volume(), 1.5);
    assert!((cube.area() - 2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)).abs() < 1e-12);
    let (m, r) = ok(cube.clone());
    assert_eq!(m, cube, "a valid mesh comes back unchanged");
    assert!(!r.flipped);
    assert_eq!(r.components, 1);
    assert_eq!(r.unreferenced_vertices, 0);
    assert!(r.degenerate_triangles.is_empty());
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    assert_eq!(r.volume, 1.5);
}

#[test]
fn l_shape_is_valid_non_convex_volume_three() {
    let l = TriMesh::l_shape();
    assert_eq!(l.volume(), 3.0);
    assert!((l.area() - 14.0).abs() < 1e-12, "{}", l.area());
    assert_eq!(l.bbox(), (DVec3::ZERO, v(2.0, 2.0, 1.0)));
    let (_, r) = ok(l);
    assert!(!r.flipped && r.components == 1 && r.warnings.is_empty());
    assert_eq!(r.volume, 3.0);
}

#[test]
fn icosphere_converges_to_the_ball_volume() {
    let r = 1.5;
    let exact = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let mut last_err = f64::INFINITY;
    for s in 0..5 {
        let m = TriMesh::icosphere(s, r);
        assert_eq!(m.vertices.len(), 10 * 4usize.pow(s) + 2);
        assert_eq!(m.triangles.len(), 20 * 4usize.pow(s));
        for p in &m.vertices {
            assert!((p.length() - r).abs() < 1e-12);
        }
        let (_, rep) = ok(m);
        assert!(!rep.flipped && rep.components == 1);
        let err = exact - rep.volume;
        assert!(err > 0.0, "inscribed polyhedron is smaller");
        if s > 1 {
            let ratio = last_err / err;
            assert!((3.5..4.5).contains(&ratio), "s = {s}: error ratio {ratio}");
        }
        last_err = err;
    }
    assert!(last_err / exact < 3e-3, "{}", last_err / exact);
}

#[test]
fn torus_converges_to_its_volume() {
    let (big, small) = (2.0, 0.5);
    let exact = 2.0 * std::f64::consts::PI.powi(2) * big * small * small;
    let mut last_err = f64::INFINITY;
    for k in [16u32, 32, 64] {
        let m = TriMesh::torus(big, small, 2 * k, k);
        assert_eq!(m.triangles.len(), (4 * k * k) as usize);
        let (_, rep) = ok(m);
        assert!(!rep.flipped && rep.components == 1);
        let err = (exact - rep.volume).abs();
        if k > 16 {
            let ratio = last_err / err;
            assert!((3.5..4.5).contains(&ratio), "k = {k}: error ratio {ratio}");
        }
        last_err = err;
    }
    assert!(last_err / exact < 3e-3, "{}", last_err / exact);
    // segment counts below 3 are raised to 3
    assert_eq!(TriMesh::torus(2.0, 0.5, 1, 0).triangles.len(), 18);
}

// ---------------------------------------------------------------------------------------------
// TriMesh::new and validation errors

#[test]
fn new_names_the_bad_index_and_coordinate() {
    let cube = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let mut t = cube.triangles.clone();
    t[5][2] = 8;
    match TriMesh::new(cube.vertices.clone(), t) {
        Err(MeshError::IndexOutOfRange {
            triangle: 5,
            index: 8,
            vertices: 8,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    for (bad, word) in [
        (f64::NAN, "NaN"),
        (f64::INFINITY, "infinite"),
        (1e300, "exceeds"),
    ] {
        let mut vs = cube.vertices.clone();
        vs[3].y = bad;
        let e = TriMesh::new(vs, cube.triangles.clone()).unwrap_err();
        match &e {
            MeshError::InvalidCoordinate {
                vertex: 3, axis: 1, ..
            } => {}
            other => panic!("{other:?}"),
        }
        let msg = e.to_string();
        assert!(msg.contains("vertex 3") && msg.contains(word), "{msg}");
    }
    // validate re-checks meshes built field by field
    let raw = TriMesh {
        vertices: cube.vertices.clone(),
        triangles: vec![[0, 1, 9]],
    };
    assert!(matches!(
        validate(raw),
        Err(MeshError::IndexOutOfRange { index: 9, .. })
    ));
    assert!(matches!(
        validate(TriMesh::default()),
        Err(MeshError::Empty { path: None })
    ));
}

#[test]
fn open_mesh_names_its_boundary_edges() {
    let mut cube = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let [a, b, c] = cube.triangles.remove(7);
    match validate(cube).unwrap_err() {
        MeshError::OpenBoundary {
            count,
            first,
            origin,
            ..
        } => {
            assert_eq!(count, 3);
            let mut got = first.clone();
            got.sort();
            // the neighbours use the removed triangle's edges in the opposite direction
            let mut want = vec![[b, a], [c, b], [a, c]];
            want.sort();
            assert_eq!(got, want);
            let msg = MeshError::OpenBoundary {
                path: None,
                count,
                first,
                origin,
            }
            .to_string();
            assert!(msg.contains("3 boundary edges"), "{msg}");
            assert!(msg.contains(&format!("{b}-{a}")), "{msg}");
        }
        e => panic!("{e}"),
    }
}

#[test]
fn non_manifold_edge_is_an_error() {
    // Two unit cubes sharing the edge x = y = 1 (same vertex indices): four triangles there.
    let a = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let b = TriMesh::cube(v(1.0, 1.0, 0.0), v(2.0, 2.0, 1.0));
    let mut vertices = a.vertices.clone();
    // b's corner k maps to a's vertex when it coincides, else a new vertex
    let map: Vec<u32> = b
        .vertices
        .iter()
        .map(|p| match vertices.iter().position(|q| q == p) {
            Some(i) => i as u32,
            None => {
                vertices.push(*p);
                (vertices.len() - 1) as u32
            }
        })
        .collect();
    let mut triangles = a.triangles.clone();
    triangles.extend(b.triangles.iter().map(|t| t.map(|i| map[i as usize])));
    let shared = [3u32, 7u32]; // (1, 1, 0) and (1, 1, 1) of cube a
    assert_eq!(vertices[3], v(1.0, 1.0, 0.0));
    assert_eq!(vertices[7], v(1.0, 1.0, 1.0));
    match validate(TriMesh::new(vertices, triangles).unwrap()).unwrap_err() {
        MeshError::NonManifold { count, first, .. } => {
            assert_eq!(count, 1);
            assert_eq!(first, vec![shared]);
        }
        e => panic!("{e}"),
    }
}

#[test]
fn inconsistent_orientation_is_an_error() {
    let mut cube = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let [a, b, c] = cube.triangles[4];
    cube.triangles[4] = [a, c, b];
    let e = validate(cube).unwrap_err();
    match &e {
        MeshError::InconsistentOrientation { count, first, .. } => {
            assert_eq!(*count, 3);
            let mut got = first.clone();
            got.sort();
            let mut want = vec![[a, c], [c, b], [b, a]];
            want.sort();
            assert_eq!(got, want);
        }
        e => panic!("{e}"),
    }
    assert!(e.to_string().contains("same direction"), "{e}");
}

#[test]
fn inward_mesh_is_flipped_with_a_warning() {
    let cube = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let inward = cube.flipped();
    assert_eq!(inward.volume(), -1.0);
    let (m, r) = ok(inward);
    assert!(r.flipped);
    assert_eq!(r.volume, 1.0);
    assert_eq!(m.volume(), 1.0);
    assert_eq!(m, cube);
    assert!(r
        .warnings
        .iter()
        .any(|w| w == "inward orientation: flipped"));
    // an outward one is not flipped
    assert!(!ok(TriMesh::l_shape()).1.flipped);
}

#[test]
fn zero_volume_closed_surfaces_are_errors() {
    // A doubly covered triangle and a doubly covered square: closed, consistent, flat.
    let tri = TriMesh::new(
        vec![v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)],
        vec![[0, 1, 2], [0, 2, 1]],
    )
    .unwrap();
    // a doubly covered surface also intersects itself: that is said first
    let e = validate(tri.clone()).unwrap_err();
    assert!(matches!(e, MeshError::SelfIntersection { .. }), "{e}");
    assert!(matches!(
        validate_with(tri, no_si()),
        Err(MeshError::ZeroVolume { .. })
    ));
    let sq = TriMesh::new(
        vec![
            v(0.1, 0.2, 0.3),
            v(1.7, 0.2, 0.9),
            v(1.7, 1.3, 0.9),
            v(0.1, 1.3, 0.3),
        ],
        // front split along 0-2, back along 1-3: every edge twice, opposite directions
        vec![[0, 1, 2], [0, 2, 3], [1, 0, 3], [1, 3, 2]],
    )
    .unwrap();
    let e = validate(sq.clone()).unwrap_err();
    assert!(matches!(e, MeshError::SelfIntersection { .. }), "{e}");
    let e = validate_with(sq, no_si()).unwrap_err();
    assert!(matches!(e, MeshError::ZeroVolume { .. }), "{e}");
    assert!(e.to_string().contains("no volume"));
}

#[test]
fn unreferenced_vertices_are_dropped_and_counted() {
    let cube = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    // insert two unused vertices at positions 0 and 5
    let mut vertices = cube.vertices.clone();
    vertices.insert(0, v(9.0, 9.0, 9.0));
    vertices.insert(5, v(-9.0, 9.0, 9.0));
    let remap = |i: u32| if i < 4 { i + 1 } else { i + 2 };
    let triangles = cube.triangles.iter().map(|t| t.map(remap)).collect();
    let (m, r) = ok(TriMesh::new(vertices, triangles).unwrap());
    assert_eq!(r.unreferenced_vertices, 2);
    assert!(r.warnings.iter().any(|w| w.contains("2 unreferenced")));
    assert_eq!(m, cube);
}

#[test]
fn zero_area_triangles_are_kept_and_reported() {
    // Split the cube edge a-b at its midpoint m: one side becomes two triangles, and the
    // sliver (a, b, m) closes the surface.
    let mut cube = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let [a, b, c] = cube.triangles[0];
    let m = cube.vertices.len() as u32;
    cube.vertices
        .push((cube.vertices[a as usize] + cube.vertices[b as usize]) * 0.5);
    cube.triangles[0] = [a, m, c];
    cube.triangles.push([m, b, c]);
    cube.triangles.push([a, b, m]);
    let (out, r) = ok(cube);
    assert_eq!(r.degenerate_triangles, vec![13]);
    assert!(r
        .warnings
        .iter()
        .any(|w| w.contains("1 zero-area triangle")));
    assert_eq!(out.triangles.len(), 14);
    assert!((r.volume - 1.0).abs() < 1e-15, "{}", r.volume);
}

#[test]
fn several_components_are_counted() {
    let a = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let b = TriMesh::icosphere(1, 0.5);
    let mut m = a.clone();
    let off = m.vertices.len() as u32;
    m.vertices
        .extend(b.vertices.iter().map(|p| *p + v(3.0, 0.0, 0.0)));
    m.triangles
        .extend(b.triangles.iter().map(|t| t.map(|i| i + off)));
    let (_, r) = ok(m.clone());
    assert_eq!(r.components, 2);
    assert!((r.volume - (1.0 + b.volume())).abs() < 1e-12);
    assert!(r.warnings.is_empty());
    // a cavity: a ball inside a big cube, inner shell inward
    let mut cav = TriMesh::cube(v(-2.0, -2.0, -2.0), v(2.0, 2.0, 2.0));
    let off = cav.vertices.len() as u32;
    cav.vertices.extend(b.vertices.iter().copied());
    cav.triangles.extend(
        b.triangles
            .iter()
            .map(|&[x, y, z]| [x + off, z + off, y + off]),
    );
    let (cm, r) = ok(cav);
    assert_eq!(r.components, 2);
    assert!(!r.flipped);
    assert!((r.volume - (64.0 - b.volume())).abs() < 1e-12);
    assert!(
        r.warnings.iter().any(|w| w.contains("inner shell")),
        "{:?}",
        r.warnings
    );
    let inside = Inside::new(&cm);
    assert!(!inside.contains(DVec3::ZERO), "the cavity is outside");
    assert!(inside.contains(v(1.5, 1.5, 1.5)));
}

// ---------------------------------------------------------------------------------------------
// loaders

/// The cube `[lo, hi]` as 6 quads, in `TriMesh::cube`'s vertex order and quad order.
fn cube_quads() -> [[u32; 4]; 6] {
    let c = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let mut q = [[0; 4]; 6];
    for f in 0..6 {
        let [a, b, cc] = c.triangles[2 * f];
        let d = c.triangles[2 * f + 1][2];
        q[f] = [a, b, cc, d];
    }
    q
}

fn cube_obj() -> String {
    let c = TriMesh::cube(CUBE_LO, CUBE_HI);
    let mut s = String::from("# a cube\nmtllib none.mtl\no cube\n");
    for (k, p) in c.vertices.iter().enumerate() {
        s += &format!("v {:?} {:?} {:?}\n", p.x, p.y, p.z);
        if k == 3 {
            s += "vt 0.5 0.5\nvn 0 0 1\ng second_group\n";
        }
    }
    for (k, q) in cube_quads().iter().enumerate() {
        let [a, b, c, d] = q.map(|i| i + 1);
        s += &match k {
            0 => format!("f {a} {b} {c} {d}\n"),
            1 => format!("f {a}/1 {b}/1 {c}/1 {d}/1\n"),
            2 => format!("f {a}//1 {b}//1 {c}//1 {d}//1 # normals\n"),
            3 => format!("usemtl red\ns 1\nf {a}/1/1 {b}/1/1 {c}/1/1 {d}/1/1\n"),
            // relative indices: -8 is vertex 1
            4 => format!(
                "f {} {} {} {}\n",
                a as i64 - 9,
                b as i64 - 9,
                c as i64 - 9,
                d as i64 - 9
            ),
            _ => format!("f {a} {b} \\\n  {c} {d}\n"),
        };
    }
    s
}

fn cube_off() -> String {
    let c = TriMesh::cube(CUBE_LO, CUBE_HI);
    let mut s = String::from("OFF\n# comment line\n8 6 12\n\n");
    for p in &c.vertices {
        s += &format!("{:?} {:?} {:?}  # vertex\n", p.x, p.y, p.z);
    }
    for (k, [a, b, cc, d]) in cube_quads().iter().enumerate() {
        if k == 2 {
            s += &format!("4 {a} {b} {cc} {d} 255 0 0\n"); // with a colour
        } else {
            s += &format!("4  {a} {b} {cc} {d}\n");
        }
    }
    s
}

fn ply_header(format: &str, double: bool, index: &str) -> String {
    let t = if double { "double" } else { "float" };
    format!(
        "ply\nformat {format} 1.0\ncomment made by a test\nelement vertex 8\nproperty {t} x\nproperty {t} y\nproperty {t} z\nproperty uchar red\nelement face 6\nproperty list uchar {index} vertex_indices\nproperty int flags\nelement edge 1\nproperty int vertex1\nproperty list ushort short stuff\nend_header\n"
    )
}

fn cube_ply_ascii() -> String {
    let c = TriMesh::cube(CUBE_LO, CUBE_HI);
    let mut s = ply_header("ascii", true, "int");
    for p in &c.vertices {
        s += &format!("{:?} {:?} {:?} 7\n", p.x, p.y, p.z);
    }
    for [a, b, cc, d] in cube_quads() {
        s += &format!("4 {a} {b} {cc} {d} 0\n");
    }
    s += "3 2 1 2\n";
    s
}

fn cube_ply_binary(big: bool, double: bool) -> Vec<u8> {
    let c = TriMesh::cube(CUBE_LO, CUBE_HI);
    let format = if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut out = ply_header(format, double, "uint").into_bytes();
    let put = |out: &mut Vec<u8>, le: &[u8]| {
        let mut b = le.to_vec();
        if big {
            b.reverse();
        }
        out.extend_from_slice(&b);
    };
    for p in &c.vertices {
        for x in p.to_array() {
            if double {
                put(&mut out, &x.to_le_bytes());
            } else {
                put(&mut out, &(x as f32).to_le_bytes());
            }
        }
        out.push(200); // red
    }
    for q in cube_quads() {
        out.push(4);
        for i in q {
            put(&mut out, &i.to_le_bytes());
        }
        put(&mut out, &(-1i32).to_le_bytes());
    }
    // the edge element: int, then a list of 2 shorts
    put(&mut out, &5i32.to_le_bytes());
    put(&mut out, &2u16.to_le_bytes());
    put(&mut out, &1i16.to_le_bytes());
    put(&mut out, &(-3i16).to_le_bytes());
    out
}

fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for ch in data.chunks(3) {
        let b = [ch[0], *ch.get(1).unwrap_or(&0), *ch.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= ch.len() {
                s.push(T[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// A glTF buffer with the unit cube as 24 vertices (4 per face, as exporters write it for
/// flat normals) and 36 u16 indices; returns (bytes, positions length).
fn gltf_cube_buffer() -> (Vec<u8>, usize) {
    let c = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let mut pos = Vec::new();
    let mut idx: Vec<u16> = Vec::new();
    for (f, q) in cube_quads().iter().enumerate() {
        for &i in q {
            let p = c.vertices[i as usize];
            for x in p.to_array() {
                pos.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        let b = 4 * f as u16;
        idx.extend_from_slice(&[b, b + 1, b + 2, b, b + 2, b + 3]);
    }
    let n = pos.len();
    for i in idx {
        pos.extend_from_slice(&i.to_le_bytes());
    }
    (pos, n)
}

fn gltf_json(buffer_uri: Option<String>, buffer_len: usize, pos_len: usize) -> String {
    let uri = match buffer_uri {
        Some(u) => format!(r#""uri": "{u}", "#),
        None => String::new(),
    };
    format!(
        r#"{{
  "asset": {{ "version": "2.0" }},
  "scene": 0,
  "scenes": [ {{ "nodes": [0, 1] }} ],
  "nodes": [
    {{ "mesh": 0, "translation": [10.0, 0.0, 0.0], "scale": [2.0, 2.0, 2.0] }},
    {{ "children": [2], "scale": [-1.0, 1.0, 1.0] }},
    {{ "mesh": 0, "translation": [1.0, 0.0, 0.0] }}
  ],
  "meshes": [ {{ "primitives": [ {{ "attributes": {{ "POSITION": 0 }}, "indices": 1, "mode": 4 }} ] }} ],
  "buffers": [ {{ {uri}"byteLength": {buffer_len} }} ],
  "bufferViews": [
    {{ "buffer": 0, "byteOffset": 0, "byteLength": {pos_len} }},
    {{ "buffer": 0, "byteOffset": {pos_len}, "byteLength": 72 }}
  ],
  "accessors": [
    {{ "bufferView": 0, "componentType": 5126, "count": 24, "type": "VEC3", "min": [0,0,0], "max": [1,1,1] }},
    {{ "bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR" }}
  ]
}}"#
    )
}

fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while b.len() % 4 != 0 {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}

/// The glTF scene: the unit cube scaled by 2 at x = 10, and mirrored in x at x = -1 .. -2.
fn gltf_expected() -> (f64, DVec3, DVec3) {
    (8.0 + 1.0, v(-2.0, 0.0, 0.0), v(12.0, 2.0, 2.0))
}

#[test]
fn loaders_read_the_same_cube() {
    let dir = TempDir::new("loaders");
    let want = TriMesh::cube(CUBE_LO, CUBE_HI);
    let files = [
        dir.file("cube.obj", cube_obj()),
        dir.file("CUBE.OBJ", cube_obj()),
        dir.file("cube.off", cube_off()),
        dir.file("cube.ply", cube_ply_ascii()),
        dir.file("cube_le.ply", cube_ply_binary(false, true)),
        dir.file("cube_be.ply", cube_ply_binary(true, true)),
    ];
    for f in &files {
        let m = load(f).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m, want, "{}", f.display());
        let (_, r) = load_validated(f).unwrap();
        assert_eq!(r.volume, 1.5);
    }
    // float coordinates: equal up to f32 rounding
    for big in [false, true] {
        let f = dir.file("cube_f32.ply", cube_ply_binary(big, false));
        let m = load(&f).unwrap();
        assert_eq!(m.triangles, want.triangles);
        for (p, q) in m.vertices.iter().zip(&want.vertices) {
            assert_eq!(*p, q.as_vec3().as_dvec3());
        }
    }
}

#[test]
fn gltf_and_glb_apply_transforms_and_merge_vertices() {
    let dir = TempDir::new("gltf");
    let (buf, pos_len) = gltf_cube_buffer();
    let embedded = gltf_json(
        Some(format!(
            "data:application/octet-stream;base64,{}",
            base64(&buf)
        )),
        buf.len(),
        pos_len,
    );
    dir.file("cube.bin", &buf);
    let external = gltf_json(Some("cube.bin".to_string()), buf.len(), pos_len);
    let files = [
        dir.file("embedded.gltf", &embedded),
        dir.file("external.gltf", &external),
        dir.file(
            "binary.glb",
            glb(&gltf_json(None, buf.len(), pos_len), &buf),
        ),
    ];
    let (volume, lo, hi) = gltf_expected();
    for f in &files {
        let m = load(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert_eq!(
            m.vertices.len(),
            16,
            "two cubes, 24 vertices each merged to 8"
        );
        assert_eq!(m.triangles.len(), 24);
        assert_eq!(m.bbox(), (lo, hi));
        let (_, r) = load_validated(f).unwrap_or_else(|e| panic!("{e}"));
        assert!(!r.flipped, "the mirrored instance keeps outward triangles");
        assert_eq!(r.components, 2);
        assert!((r.volume - volume).abs() < 1e-12, "{}", r.volume);
    }
    // a missing external buffer names the buffer
    let f = dir.file(
        "missing.gltf",
        gltf_json(Some("nope.bin".into()), buf.len(), pos_len),
    );
    let e = load(&f).unwrap_err();
    assert!(matches!(e, MeshError::Invalid { .. }), "{e}");
    assert!(
        e.to_string().contains("nope.bin") && e.to_string().contains("missing.gltf"),
        "{e}"
    );
    // malformed JSON: a Parse error with its line
    let bad = embedded.replacen("\"scene\": 0,", "\"scene\": 0,,", 1);
    let f = dir.file("bad.gltf", bad);
    match load(&f).unwrap_err() {
        MeshError::Parse { line, .. } => assert_eq!(line, 3),
        e => panic!("{e}"),
    }
    // indices out of range name the primitive
    let f = dir.file(
        "range.gltf",
        embedded.replace("\"count\": 24", "\"count\": 20"),
    );
    let e = load(&f).unwrap_err();
    assert!(e.to_string().contains("mesh 0 primitive 0"), "{e}");
}

/// `(file name, text, expected line, words in the message)`.
fn expect_parse_error(dir: &TempDir, name: &str, text: &str, line: usize, words: &[&str]) {
    let f = dir.file(name, text);
    let e = load(&f).unwrap_err();
    match &e {
        MeshError::Parse { line: l, path, .. } => {
            assert_eq!(*l, line, "{name}: {e}");
            assert_eq!(path, &f);
        }
        _ => panic!("{name}: expected a Parse error, got {e}"),
    }
    let msg = e.to_string();
    assert!(msg.contains(&format!("{name}:{line}:")), "{msg}");
    for w in words {
        assert!(msg.contains(w), "{name}: '{w}' not in: {msg}");
    }
}

#[test]
fn malformed_obj_off_ply_name_the_line() {
    let dir = TempDir::new("malformed");
    let head = "# c\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
    let cases: &[(&str, String, usize, &[&str])] = &[
        ("short.obj", format!("{head}v 1 2\n"), 6, &["3 coordinates, found 2"]),
        ("word.obj", format!("{head}v 1 x 2\n"), 6, &["'x' is not a number"]),
        ("nan.obj", format!("{head}v 1 nan 2\n"), 6, &["y coordinate is NaN"]),
        ("huge.obj", format!("{head}v 1 2 1e300\n"), 6, &["z coordinate", "exceeds"]),
        ("face.obj", format!("{head}f 1 2\n"), 6, &["at least 3 vertices, found 2"]),
        ("ref.obj", format!("{head}f 1 2 a/1\n"), 6, &["'a/1' is not a vertex reference"]),
        ("zero.obj", format!("{head}f 0 1 2\n"), 6, &["index 0"]),
        ("range.obj", format!("{head}f 1 2 3\nf 1 2 9\nf 1 2 4\n"), 7, &["vertex index 9", "4 vertices"]),
        ("rel.obj", format!("{head}f -1 -2 -7\n"), 6, &["relative vertex index -7"]),
        ("cont.obj", format!("{head}f 1 2 \\"), 6, &["continuation"]),
        ("header.off", "OFX\n".to_string(), 1, &["expected the OFF header"]),
        ("counts.off", "OFF\n# c\n3\n".to_string(), 3, &["counts"]),
        ("vertex.off", "OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n".to_string(), 4, &["3 coordinates"]),
        ("index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n".to_string(), 6, &["vertex index 3", "3 vertices"]),
        ("few.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_string(), 6, &["ends after 1 of the 2 faces"]),
        ("size.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n".to_string(), 6, &["needs 4 indices, found 3"]),
        ("extra.off", "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n".to_string(), 6, &["unexpected data"]),
        ("magic.ply", "plx\n".to_string(), 1, &["not a PLY file"]),
        ("format.ply", "ply\nformat binary 1.0\n".to_string(), 2, &["unknown format"]),
        ("type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\n".to_string(), 4, &["unknown property type 'quad'"]),
        ("noend.ply", "ply\nformat ascii 1.0\nelement vertex 0\n".to_string(), 3, &["end_header"]),
        (
            "value.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 one 0\n3 0 1 2\n".to_string(),
            12,
            &["vertex 2", "'one' is not a number"],
        ),
        (
            "faceidx.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n\n3 0 1 5\n".to_string(),
            14,
            &["face 0", "vertex index 5"],
        ),
        (
            "count.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0 9\n0 1 0\n".to_string(),
            9,
            &["vertex 1", "expected 3 values, found 4"],
        ),
    ];
    for (name, text, line, words) in cases {
        expect_parse_error(&dir, name, text, *line, words);
    }
}

#[test]
fn binary_ply_errors_name_the_element() {
    let dir = TempDir::new("plybin");
    let full = cube_ply_binary(false, true);
    // truncated inside face 3: header + 8 vertices (8 * 25 bytes) + 3 faces (21 bytes) + 5
    let header = ply_header("binary_little_endian", true, "uint").len();
    let cut = header + 8 * 25 + 3 * 21 + 5;
    let f = dir.file("cut.ply", &full[..cut]);
    let e = load(&f).unwrap_err();
    match &e {
        MeshError::Invalid { element, .. } => assert_eq!(element, "face 3"),
        _ => panic!("{e}"),
    }
    assert!(
        e.to_string().contains("cut.ply") && e.to_string().contains("truncated"),
        "{e}"
    );
    // a bad index in face 1
    let mut bad = full.clone();
    let at = header + 8 * 25 + 21 + 1 + 4; // second index of face 1
    bad[at..at + 4].copy_from_slice(&77u32.to_le_bytes());
    let f = dir.file("index.ply", &bad);
    let e = load(&f).unwrap_err();
    assert!(
        e.to_string().contains("face 1") && e.to_string().contains("vertex index 77"),
        "{e}"
    );
    // a NaN coordinate in vertex 2
    let mut nan = full;
    let at = header + 2 * 25 + 8;
    nan[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    let e = load(&dir.file("nan.ply", &nan)).unwrap_err();
    assert!(
        e.to_string().contains("vertex 2") && e.to_string().contains("y coordinate is NaN"),
        "{e}"
    );
}

#[test]
fn unsupported_missing_and_empty_files() {
    let dir = TempDir::new("misc");
    let e = load(&dir.file("a.stl", "solid")).unwrap_err();
    assert!(matches!(e, MeshError::Unsupported { .. }), "{e}");
    assert!(e.to_string().contains(".stl"), "{e}");
    let e = load(&dir.file("noext", "v 0 0 0")).unwrap_err();
    assert!(matches!(e, MeshError::Unsupported { .. }), "{e}");
    let missing = dir.0.join("missing.obj");
    let e = load(&missing).unwrap_err();
    assert!(matches!(e, MeshError::Io { .. }), "{e}");
    assert!(e.to_string().contains("missing.obj"), "{e}");
    let e = load(&dir.file("points.obj", "v 0 0 0\nv 1 1 1\n")).unwrap_err();
    assert!(matches!(e, MeshError::Empty { path: Some(_) }), "{e}");
    let e = load(&dir.file("binary.off", "OFF BINARY\n")).unwrap_err();
    assert!(matches!(e, MeshError::Unsupported { .. }), "{e}");
    // validation errors from load_validated carry the path
    let mut open = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    open.triangles.pop();
    let mut s = String::new();
    for p in &open.vertices {
        s += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for [a, b, c] in &open.triangles {
        s += &format!("f {} {} {}\n", a + 1, b + 1, c + 1);
    }
    let f = dir.file("open.obj", s);
    let e = load_validated(&f).unwrap_err();
    assert!(matches!(e, MeshError::OpenBoundary { count: 3, .. }), "{e}");
    assert_eq!(e.path(), Some(f.as_path()));
    assert!(e.to_string().starts_with(&f.display().to_string()), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Inside

/// Lattice coordinates including every face, edge and vertex coordinate of the box and of the
/// L-shape, and points outside.
fn lattice(values: &[f64]) -> Vec<DVec3> {
    let mut out = Vec::new();
    for &x in values {
        for &y in values {
            for &z in values {
                out.push(v(x, y, z));
            }
        }
    }
    out
}

#[test]
fn contains_is_exact_on_the_cube_boundary() {
    for (lo, hi) in [(DVec3::ZERO, DVec3::ONE), (CUBE_LO, CUBE_HI)] {
        let cube = TriMesh::cube(lo, hi);
        let inside = Inside::new(&cube);
        // per axis: outside below, on lo, between, on the diagonals' crossings, on hi, above
        let per_axis = |a: usize| {
            let (l, h) = (lo[a], hi[a]);
            vec![l - 1.0, l, l + (h - l) * 0.25, (l + h) * 0.5, h, h + 0.5]
        };
        let (xs, ys, zs) = (per_axis(0), per_axis(1), per_axis(2));
        let mut n = 0;
        for &x in &xs {
            for &y in &ys {
                for &z in &zs {
                    let p = v(x, y, z);
                    assert_eq!(
                        inside.contains(p),
                        in_half_open(p, lo, hi),
                        "{p} in [{lo}, {hi}]"
                    );
                    n += 1;
                }
            }
        }
        assert_eq!(n, 216);
        // rays along the face diagonals (y = z on the unit cube's x faces) and through
        // vertices, points on the diagonals themselves
        if lo == DVec3::ZERO {
            for t in [0.0, 0.125, 0.5, 0.75, 1.0] {
                for x in [-1.0, 0.0, 0.5, 1.0, 2.0] {
                    for p in [v(x, t, t), v(x, t, 1.0 - t), v(t, x, t), v(t, t, x)] {
                        assert_eq!(inside.contains(p), in_half_open(p, lo, hi), "{p}");
                    }
                }
            }
        }
    }
}

#[test]
fn contains_is_exact_on_the_l_shape_boundary() {
    let l = TriMesh::l_shape();
    let inside = Inside::new(&l);
    let b1 = (DVec3::ZERO, v(2.0, 1.0, 1.0));
    let b2 = (DVec3::ZERO, v(1.0, 2.0, 1.0));
    let vals: Vec<f64> = (-2..=10).map(|k| f64::from(k) * 0.25).collect();
    let mut inside_count = 0;
    for p in lattice(&vals) {
        let want = in_half_open(p, b1.0, b1.1) || in_half_open(p, b2.0, b2.1);
        assert_eq!(inside.contains(p), want, "{p}");
        inside_count += usize::from(want);
    }
    assert!(inside_count > 100);
    // the same answers for a translated copy (the rule is translation-invariant)
    let t = v(-3.0, 0.5, 7.0);
    let moved = TriMesh {
        vertices: l.vertices.iter().map(|p| *p + t).collect(),
        triangles: l.triangles.clone(),
    };
    let inside2 = Inside::new(&moved);
    for p in lattice(&vals) {
        assert_eq!(inside2.contains(p + t), inside.contains(p), "{p}");
    }
}

#[test]
fn contains_agrees_with_the_winding_number() {
    let shapes = [
        TriMesh::icosphere(3, 1.0),
        TriMesh::torus(1.0, 0.4, 40, 20),
        TriMesh::l_shape(),
        TriMesh::icosphere(2, 1.0).flipped().flipped(),
    ];
    let mut rng = Rng(0x1234_5678_9ABC_DEF1);
    for m in &shapes {
        let inside = Inside::new(m);
        let (lo, hi) = m.bbox();
        let pad = (hi - lo) * 0.1;
        let (mut yes, mut no) = (0, 0);
        for _ in 0..2000 {
            let p = rng.point(lo - pad, hi + pad);
            let w = inside.winding_number(p);
            assert!(
                w.abs() < 1e-6 || (w - 1.0).abs() < 1e-6,
                "winding number {w} at {p}"
            );
            let c = inside.contains(p);
            assert_eq!(c, w > 0.5, "{p}: winding {w}");
            if c {
                yes += 1;
            } else {
                no += 1;
            }
        }
        assert!(yes > 100 && no > 100, "{yes} / {no}");
    }
}

#[test]
fn rays_through_vertices_and_edges_of_a_sphere() {
    // Points whose +x ray passes exactly through a vertex (same y, z) or an edge midpoint
    // of the icosphere; the points themselves are off the surface.
    let m = TriMesh::icosphere(2, 1.0);
    let inside = Inside::new(&m);
    let mut targets: Vec<DVec3> = m.vertices.clone();
    for t in &m.triangles {
        targets.push((m.vertices[t[0] as usize] + m.vertices[t[1] as usize]) * 0.5);
    }
    let mut checked = 0;
    for q in targets {
        for x in [-3.0, -0.25, 0.0, 0.25, 3.0] {
            let p = v(x, q.y, q.z);
            let w = inside.winding_number(p);
            if x == q.x || !(w.abs() < 1e-3 || (w - 1.0).abs() < 1e-3) {
                continue; // on or too close to the surface for the floating-point check
            }
            assert_eq!(inside.contains(p), w > 0.5, "{p}: winding {w}");
            checked += 1;
        }
    }
    assert!(checked > 1000, "{checked}");
}

#[test]
fn points_on_vertices_follow_the_perturbation_rule() {
    // On the cube every vertex, edge and face point is decided by the half-open rule; here
    // the corners themselves and the edge midpoints, for both orientations of the input.
    let cube = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let inside = Inside::new(&cube);
    for p in &cube.vertices {
        // only the corner (1, 1, 1) is in (0, 1]^3
        assert_eq!(inside.contains(*p), *p == DVec3::ONE, "{p}");
    }
    assert!(!inside.contains(v(f64::NAN, 0.5, 0.5)));
    assert!(!inside.contains(v(1e300, 0.5, 0.5)));
    assert!(inside.contains(v(0.5, 0.5, 0.5)));
    assert_eq!(inside.num_triangles(), 12);
    assert_eq!(inside.bbox(), (DVec3::ZERO, DVec3::ONE));
}

#[test]
fn surface_points_match_a_small_real_shift() {
    // contains(p) answers for p - (e, e^2, e^3), e -> 0+; for a small real e the shifted point
    // is off the surface and must get the same answer. Vertices lie exactly on the surface.
    let e = 1.0 / 65536.0;
    let shift = v(e, e * e, e * e * e);
    let mut tested = 0;
    for m in [
        TriMesh::icosphere(2, 1.0),
        TriMesh::torus(1.0, 0.4, 24, 12),
        TriMesh::l_shape(),
        TriMesh::cube(CUBE_LO, CUBE_HI),
    ] {
        let inside = Inside::new(&m);
        let mut yes = 0;
        for &p in &m.vertices {
            let c = inside.contains(p);
            assert_eq!(c, inside.contains(p - shift), "{p}");
            yes += usize::from(c);
            tested += 1;
        }
        assert!(
            yes > 0 && yes < m.vertices.len(),
            "{yes} of {}",
            m.vertices.len()
        );
    }
    assert!(tested > 400);
}

// ---------------------------------------------------------------------------------------------
// sampling

#[test]
fn samples_are_inside_deterministic_and_thread_independent() {
    let l = TriMesh::l_shape();
    let pts = sample_inside(&l, 20_000, 7);
    assert_eq!(pts.len(), 20_000);
    let b1 = (DVec3::ZERO, v(2.0, 1.0, 1.0));
    let b2 = (DVec3::ZERO, v(1.0, 2.0, 1.0));
    for p in &pts {
        assert!(
            in_half_open(*p, b1.0, b1.1) || in_half_open(*p, b2.0, b2.1),
            "{p}"
        );
    }
    // centroid of the L: (2 (1, .5, .5) + (.5, 1.5, .5)) / 3
    let mean = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    assert!(
        (mean - v(2.5 / 3.0, 2.5 / 3.0, 0.5)).length() < 0.02,
        "{mean}"
    );
    // share in the arm x < 1, y > 1: a third
    let arm = pts.iter().filter(|p| p.y > 1.0).count() as f64 / pts.len() as f64;
    assert!((arm - 1.0 / 3.0).abs() < 0.02, "{arm}");
    assert_eq!(sample_inside(&l, 20_000, 7), pts, "same seed, same points");
    assert_ne!(sample_inside(&l, 100, 8), pts[..100].to_vec());
    assert_eq!(sample_inside(&l, 100, 7), pts[..100].to_vec(), "a prefix");
    let in_pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sample_inside(&TriMesh::icosphere(2, 1.0), 5000, 3))
    };
    let one = in_pool(1);
    assert_eq!(one, in_pool(3));
    assert_eq!(one.len(), 5000);
    let ball = Inside::new(&TriMesh::icosphere(2, 1.0));
    assert!(one.iter().all(|p| ball.contains(*p) && p.length() < 1.0));
    assert!(sample_inside(&l, 0, 1).is_empty());
    assert!(sample_inside(&TriMesh::default(), 10, 1).is_empty());
}

// ---------------------------------------------------------------------------------------------
// self-intersections

#[test]
fn self_intersections_exact() {
    for m in [
        TriMesh::cube(DVec3::ZERO, DVec3::ONE),
        TriMesh::l_shape(),
        TriMesh::icosphere(3, 1.0),
        TriMesh::torus(1.0, 0.3, 30, 12),
    ] {
        assert_eq!(self_intersections(&m, 10), Vec::<[u32; 2]>::new());
    }
    // two overlapping cubes: many pairs, truncated to max, sorted
    let a = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let mut m = a.clone();
    m.vertices
        .extend(a.vertices.iter().map(|p| *p + DVec3::splat(0.5)));
    m.triangles
        .extend(a.triangles.iter().map(|t| t.map(|i| i + 8)));
    let all = self_intersections(&m, usize::MAX);
    assert!(all.len() > 4, "{all:?}");
    assert!(all.iter().all(|&[i, j]| i < 12 && j >= 12));
    assert!(all.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(self_intersections(&m, 3), all[..3].to_vec());
    match check_self_intersections(&m) {
        Err(MeshError::SelfIntersection { pairs, .. }) => {
            assert_eq!(
                pairs,
                all[..voronoi_clip::mesh::ERROR_EXAMPLES.min(all.len())].to_vec()
            )
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(check_self_intersections(&a), Ok(()));
    // cubes touching along a face (separate vertices): touching counts
    let mut t = a.clone();
    t.vertices
        .extend(a.vertices.iter().map(|p| *p + v(1.0, 0.0, 0.0)));
    t.triangles
        .extend(a.triangles.iter().map(|tr| tr.map(|i| i + 8)));
    assert!(!self_intersections(&t, 10).is_empty());
    // a vertex pushed through the opposite face
    let mut dent = TriMesh::icosphere(1, 1.0);
    let k = dent
        .vertices
        .iter()
        .position(|p| p.z > 0.99)
        .expect("a pole");
    dent.vertices[k] = v(0.0, 0.0, -1.5);
    assert!(!self_intersections(&dent, 10).is_empty());
    // a triangle folded onto its neighbour across their shared edge (coplanar, same side)
    let fold = TriMesh::new(
        vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(0.5, 0.5, 0.0),
        ],
        vec![[0, 1, 2], [1, 0, 3]],
    )
    .unwrap();
    assert_eq!(self_intersections(&fold, 10), vec![[0, 1]]);
    // ... and unfolded (other side): only the shared edge
    let flat = TriMesh::new(
        vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(0.5, -0.5, 0.0),
        ],
        vec![[0, 1, 2], [1, 0, 3]],
    )
    .unwrap();
    assert!(self_intersections(&flat, 10).is_empty());
    // sharing one vertex: a fan blade through the other triangle, and one that only touches
    let pierce = TriMesh::new(
        vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(0.2, 0.2, -1.0),
            v(0.2, 0.2, 1.0),
        ],
        vec![[0, 1, 2], [0, 3, 4]],
    )
    .unwrap();
    assert_eq!(self_intersections(&pierce, 10), vec![[0, 1]]);
    let touch = TriMesh::new(
        vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(-0.2, -0.2, -1.0),
            v(-0.2, -0.2, 1.0),
        ],
        vec![[0, 1, 2], [0, 3, 4]],
    )
    .unwrap();
    assert!(self_intersections(&touch, 10).is_empty());
    // duplicate triangle
    let dup = TriMesh::new(a.vertices.clone(), vec![[0, 1, 2], [2, 0, 1]]).unwrap();
    assert_eq!(self_intersections(&dup, 10), vec![[0, 1]]);
}

/// Floating-point interval test (Moller) for two triangles in general position: `Some(answer)`
/// when the margins are clear, `None` when the float test cannot be trusted.
fn float_tri_tri(p: [DVec3; 3], q: [DVec3; 3]) -> Option<bool> {
    let n1 = (p[1] - p[0]).cross(p[2] - p[0]);
    let n2 = (q[1] - q[0]).cross(q[2] - q[0]);
    let dp = p.map(|x| n2.dot(x - q[0]) / n2.length());
    let dq = q.map(|x| n1.dot(x - p[0]) / n1.length());
    if dp.iter().chain(&dq).any(|d| d.abs() < 1e-9) {
        return None;
    }
    let sides = |d: [f64; 3]| d.iter().all(|&x| x > 0.0) || d.iter().all(|&x| x < 0.0);
    if sides(dp) || sides(dq) {
        return Some(false);
    }
    let dir = n1.cross(n2);
    let interval = |t: [DVec3; 3], d: [f64; 3]| {
        let mut v = Vec::new();
        for k in 0..3 {
            let (i, j) = (k, (k + 1) % 3);
            if (d[i] > 0.0) != (d[j] > 0.0) {
                v.push((t[i] + (t[j] - t[i]) * (d[i] / (d[i] - d[j]))).dot(dir));
            }
        }
        (v[0].min(v[1]), v[0].max(v[1]))
    };
    let (a, b) = (interval(p, dp), interval(q, dq));
    let overlap = a.1.min(b.1) - a.0.max(b.0);
    if overlap.abs() < 1e-9 * dir.length() {
        return None;
    }
    Some(overlap > 0.0)
}

#[test]
fn self_intersections_match_brute_force_on_a_triangle_soup() {
    let mut rng = Rng(0xDEAD_BEEF_1234_5678);
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for t in 0..150u32 {
        let c = rng.point(DVec3::ZERO, DVec3::splat(4.0));
        for _ in 0..3 {
            vertices.push(c + rng.point(DVec3::splat(-0.6), DVec3::splat(0.6)));
        }
        triangles.push([3 * t, 3 * t + 1, 3 * t + 2]);
    }
    let soup = TriMesh::new(vertices, triangles).unwrap();
    let got = self_intersections(&soup, usize::MAX);
    let mut want = Vec::new();
    let mut unsure = 0;
    for i in 0..150u32 {
        for j in i + 1..150 {
            let p = soup.triangles[i as usize].map(|k| soup.vertices[k as usize]);
            let q = soup.triangles[j as usize].map(|k| soup.vertices[k as usize]);
            match float_tri_tri(p, q) {
                Some(true) => want.push([i, j]),
                Some(false) => {}
                None => {
                    unsure += 1;
                    if got.contains(&[i, j]) {
                        want.push([i, j]);
                    }
                }
            }
        }
    }
    assert!(want.len() > 20, "{}", want.len());
    assert!(unsure < 5, "{unsure}");
    assert_eq!(got, want);
}

// ---------------------------------------------------------------------------------------------
// the shared real meshes

fn real_mesh_files() -> Option<Vec<PathBuf>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models");
    let root = if root.is_dir() {
        root
    } else {
        PathBuf::from("/work/shared/models")
    };
    if !root.is_dir() {
        return None;
    }
    let mut files = Vec::new();
    for dir in [root.clone(), root.join("psb")] {
        let Ok(rd) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "obj") {
                files.push(p);
            }
        }
    }
    files.sort();
    Some(files)
}

/// The shared meshes that intersect themselves, with the number of intersecting pairs.
const SELF_INTERSECTING: [(&str, usize); 2] = [("dragon.obj", 27), ("horse.obj", 4)];

#[test]
fn real_meshes_load_and_validate() {
    let Some(files) = real_mesh_files() else {
        test_skip::skip_or_fail("shared", "shared/models not found: real-mesh test skipped");
        return;
    };
    assert!(files.len() >= 30, "{} files", files.len());
    let mut total = 0.0;
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let t0 = Instant::now();
        let result = load_validated(f);
        let secs = t0.elapsed().as_secs_f64();
        total += secs;
        if name == "stanford-bunny.obj" {
            match result {
                Err(MeshError::OpenBoundary {
                    count, first, path, ..
                }) => {
                    assert_eq!(count, 223);
                    assert_eq!(first.len(), voronoi_clip::mesh::ERROR_EXAMPLES);
                    assert_eq!(path.as_deref(), Some(f.as_path()));
                }
                other => panic!("{name}: expected OpenBoundary, got {other:?}"),
            }
            // the vertices are there, 1113 of them unused
            let m = load(f).unwrap();
            assert_eq!(m.vertices.len(), 35947);
            let mut used = vec![false; m.vertices.len()];
            for t in &m.triangles {
                for &i in t {
                    used[i as usize] = true;
                }
            }
            assert_eq!(used.iter().filter(|u| !**u).count(), 1113);
            eprintln!("{name:32} open, as documented ({secs:.3} s)");
            continue;
        }
        // Two of the thesis's meshes fold through themselves in a few places (exact test):
        // refused as they are; valid otherwise.
        let result = match SELF_INTERSECTING.iter().find(|(n, _)| *n == name) {
            Some(&(_, pairs)) => {
                match &result {
                    Err(MeshError::SelfIntersection { pairs: p, .. }) => {
                        assert_eq!(p.len(), pairs.min(voronoi_clip::mesh::ERROR_EXAMPLES))
                    }
                    other => panic!("{name}: expected SelfIntersection, got {other:?}"),
                }
                load_validated_with(f, no_si())
            }
            None => result,
        };
        let (m, r) = result.unwrap_or_else(|e| panic!("{e}"));
        assert!(r.volume > 0.0 && m.volume() > 0.0, "{name}");
        assert_eq!(r.flipped, name == "horse.obj", "{name}");
        assert_eq!(r.components, 1, "{name}");
        eprintln!(
            "{name:32} {:>7} triangles, volume {:.5e}, flipped {}, {secs:.3} s",
            m.triangles.len(),
            r.volume,
            r.flipped
        );
    }
    eprintln!("total load + validate: {total:.2} s");
}

#[test]
fn real_mesh_inside_and_sampling() {
    let Some(files) = real_mesh_files() else {
        test_skip::skip_or_fail("shared", "shared/models not found: real-mesh test skipped");
        return;
    };
    for name in ["bunny-3k.obj", "fertility.obj", "horse.obj"] {
        let Some(f) = files.iter().find(|f| f.ends_with(name)) else {
            continue;
        };
        // (horse.obj intersects itself in 4 pairs of triangles: tested as it is)
        let (m, _) = load_validated_with(f, no_si()).unwrap();
        let inside = Inside::new(&m);
        let (lo, hi) = m.bbox();
        let mut rng = Rng(99);
        for _ in 0..200 {
            let p = rng.point(lo, hi);
            let w = inside.winding_number(p);
            if (w - 0.5).abs() < 0.45 {
                continue;
            }
            assert_eq!(inside.contains(p), w > 0.5, "{name}: {p} winding {w}");
        }
        let t0 = Instant::now();
        let pts = sample_inside(&m, 10_000, 1);
        assert_eq!(pts.len(), 10_000);
        eprintln!(
            "{name}: 10^4 samples in {:.3} s",
            t0.elapsed().as_secs_f64()
        );
        let mut k = 0;
        for p in pts.iter().step_by(100) {
            assert!(inside.winding_number(*p) > 0.5, "{name}: sample {p}");
            k += 1;
        }
        assert_eq!(k, 100);
    }
}

// ---------------------------------------------------------------------------------------------
// issue 16: self-intersecting meshes refused for what they are; errors point into the file

/// `fixtures/cube.obj`: 8 `v` lines (2-9) after a comment, then 12 `f` lines (10-21).
const CUBE_OBJ: &str = include_str!("../../../fixtures/cube.obj");

#[test]
fn closed_mesh_pushed_through_itself_is_refused_as_self_intersecting() {
    let dir = TempDir::new("pushed");
    // vertex 8 (1, 1, 1) pushed through the bottom face: still closed, manifold, oriented
    let text = CUBE_OBJ.replace("v 1 1 1\n", "v 0.6 0.7 -0.5\n");
    assert_ne!(text, CUBE_OBJ);
    let f = dir.file("pushed.obj", &text);
    let e = load_validated(&f).unwrap_err();
    let MeshError::SelfIntersection { pairs, origin, .. } = &e else {
        panic!("expected SelfIntersection, got {e}");
    };
    let (mesh, report) = load_validated_with(&f, no_si()).expect("closed topology");
    assert!(report.volume > 0.0);
    assert_eq!(
        pairs,
        &self_intersections(&mesh, voronoi_clip::mesh::ERROR_EXAMPLES)
    );
    let [a, b] = pairs[0];
    assert_eq!(origin.triangles[..2], [a, b]);
    // every OBJ face is one triangle here: triangle t is the face at line 10 + t
    assert_eq!(origin.lines[..2], [10 + a as usize, 10 + b as usize]);
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}: the surface intersects itself", f.display())),
        "{msg}"
    );
    assert!(
        msg.contains(&format!(
            "triangles {a} and {b} intersect (faces at lines {} and {})",
            10 + a,
            10 + b
        )),
        "{msg}"
    );
    assert!(msg.contains("numbered from 0"), "{msg}");
    // the same with OFF and ASCII PLY lines, and without lines in binary PLY
    let m = &mesh;
    let mut off = format!("OFF\n{} {} 0\n", m.vertices.len(), m.triangles.len());
    let mut ply = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        m.vertices.len(),
        m.triangles.len()
    );
    for p in &m.vertices {
        off += &format!("{:?} {:?} {:?}\n", p.x, p.y, p.z);
        ply += &format!("{:?} {:?} {:?}\n", p.x, p.y, p.z);
    }
    for [x, y, z] in &m.triangles {
        off += &format!("3 {x} {y} {z}\n");
        ply += &format!("3 {x} {y} {z}\n");
    }
    let e = load_validated(&dir.file("pushed.off", &off)).unwrap_err();
    let at = |first: usize| {
        format!(
            "(faces at lines {} and {})",
            first + a as usize,
            first + b as usize
        )
    };
    assert!(e.to_string().contains(&at(11)), "{e}");
    let e = load_validated(&dir.file("pushed.ply", &ply)).unwrap_err();
    assert!(e.to_string().contains(&at(18)), "{e}");
    let e = check_self_intersections(m).unwrap_err();
    assert!(
        e.to_string()
            .contains(&format!("triangles {a} and {b} intersect")),
        "{e}"
    );
}

#[test]
fn topology_errors_number_obj_vertices_from_1_and_give_the_face_line() {
    let dir = TempDir::new("topology");
    let lines: Vec<&str> = CUBE_OBJ.lines().collect();
    assert_eq!(lines[20], "f 5 8 7");
    // open: the last face removed; its neighbours' edges 5-7 (face `f 1 5 7`, line 10), 8-5, 7-8
    let f = dir.file("open.obj", lines[..20].join("\n"));
    let e = load_validated(&f).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, MeshError::OpenBoundary { count: 3, .. }),
        "{msg}"
    );
    assert!(
        msg.contains("between vertices 5-7, 8-5, 7-8 (numbered from 1 as in the file)"),
        "{msg}"
    );
    assert!(msg.contains("the first is in the face at line 10"), "{msg}");
    // the fields stay 0-based
    if let MeshError::OpenBoundary { first, origin, .. } = &e {
        assert_eq!(first[0], [4, 6]);
        assert_eq!(
            origin,
            &Origin {
                vertex_base: 1,
                triangles: vec![0, 11, 3][..1]
                    .iter()
                    .copied()
                    .chain(origin.triangles[1..].iter().copied())
                    .collect(),
                lines: origin.lines.clone(),
            }
        );
        assert_eq!(origin.lines[0], 10);
    }
    // inconsistent: the first face reversed (line 10)
    let mut flip = lines.clone();
    flip[9] = "f 1 7 5";
    let e = load_validated(&dir.file("flip.obj", flip.join("\n"))).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, MeshError::InconsistentOrientation { .. }),
        "{msg}"
    );
    assert!(
        msg.contains("between vertices 5-1, 1-7, 7-5 (numbered from 1"),
        "{msg}"
    );
    assert!(msg.contains("at line 10"), "{msg}");
    // non-manifold: a 13th face on edges 1-5, 1-6 and 5-6 (line 22)
    let mut nm = lines.clone();
    nm.push("f 1 5 6");
    let e = load_validated(&dir.file("nm.obj", nm.join("\n"))).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, MeshError::NonManifold { .. }), "{msg}");
    assert!(
        msg.contains("between vertices 1-5, 1-6, 5-6 (numbered from 1"),
        "{msg}"
    );
    assert!(msg.contains("at line 10"), "{msg}");
    // OFF counts from 0, and has lines; a mesh in memory has neither
    let off = "OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n";
    let e = load_validated(&dir.file("open.off", off)).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("(0-based); the first is in the face at line"),
        "{msg}"
    );
    let mut open = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    open.triangles.pop();
    let msg = validate(open).unwrap_err().to_string();
    assert!(
        msg.contains("(0-based); the first is in triangle "),
        "{msg}"
    );
}

#[test]
fn ply_counts_beyond_the_file_are_reported_as_counts() {
    let dir = TempDir::new("plycount");
    for (name, body) in [
        ("big.ply", cube_ply_binary(false, true)),
        ("big_ascii.ply", cube_ply_ascii().into_bytes()),
    ] {
        let text = String::from_utf8_lossy(&body).into_owned();
        let at = text.find("element vertex 8\n").unwrap();
        let mut bytes = body[..at].to_vec();
        bytes.extend_from_slice(b"element vertex 4000000000\n");
        bytes.extend_from_slice(&body[at + "element vertex 8\n".len()..]);
        let f = dir.file(name, &bytes);
        let e = load(&f).unwrap_err();
        match &e {
            MeshError::Parse { line, .. } => assert_eq!(*line, 4, "{e}"),
            _ => panic!("{name}: expected a Parse error, got {e}"),
        }
        let msg = e.to_string();
        assert!(
            msg.contains("element vertex declares 4000000000 instances"),
            "{msg}"
        );
        assert!(!msg.contains("coordinate"), "{msg}");
        // and the reader of vertex properties says the same
        let e = voronoi_clip::mesh::ply::read_vertex_properties(&f, &bytes, &["x"]).unwrap_err();
        assert!(e.to_string().contains("4000000000"), "{e}");
    }
    // a count that fits is read as before; a later element too large is named
    let mut ok = cube_ply_ascii();
    assert!(load(&dir.file("ok.ply", &ok)).is_ok());
    ok = ok.replace("element face 6\n", "element face 70\n");
    let e = load(&dir.file("faces.ply", &ok)).unwrap_err();
    assert!(
        e.to_string().contains("element face declares 70 instances"),
        "{e}"
    );
}

#[test]
fn t_junction_closed_by_a_sliver_is_not_a_self_intersection() {
    // the cube of zero_area_triangles_are_kept_and_reported, and the same with a real fold
    let mut cube = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let [a, b, c] = cube.triangles[0];
    let m = cube.vertices.len() as u32;
    cube.vertices
        .push((cube.vertices[a as usize] + cube.vertices[b as usize]) * 0.5);
    cube.triangles[0] = [a, m, c];
    cube.triangles.push([m, b, c]);
    cube.triangles.push([a, b, m]);
    assert!(self_intersections(&cube, 10).is_empty());
    // without the sliver the T-junction's triangles still touch (and the surface is open)
    let mut open = cube.clone();
    open.triangles.pop();
    assert!(!self_intersections(&open, 10).is_empty());
}
