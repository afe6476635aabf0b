//! The animated glTF writer: read back by the `gltf` crate, and checked by the Khronos glTF
//! validator (npm `gltf-validator`, run by node) where it is installed.

use glam::{DQuat, DVec3};
use mesh_io::write::{write_animated_glb, RigidAnimation, RigidNode};
use std::path::PathBuf;
use std::process::Command;

/// A unit tetrahedron.
fn tet() -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let v = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
    let t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    (v, t)
}

/// Two tetrahedra sharing one mesh over three key times, the second hidden at the last, and a
/// third growing to twice its size by a morph target.
fn glb_bytes() -> Vec<u8> {
    let (v, t) = tet();
    let big: Vec<DVec3> = v.iter().map(|p| *p * 2.0).collect();
    let mut nodes: Vec<RigidNode<'_>> = (0..2)
        .map(|i| RigidNode {
            name: format!("cell_{i}"),
            vertices: &v,
            triangles: &t,
            morph: None,
        })
        .collect();
    nodes.push(RigidNode {
        name: "cell_2".into(),
        vertices: &v,
        triangles: &t,
        morph: Some(&big),
    });
    let poses = (0..3)
        .map(|k| {
            (0..3)
                .map(|i| {
                    let q = DQuat::from_rotation_y(0.4 * k as f64);
                    (q, DVec3::new(2.0 * i as f64, -0.5 * k as f64, 0.0))
                })
                .collect()
        })
        .collect();
    let anim = RigidAnimation {
        nodes,
        times: vec![0.0, 0.5, 1.0],
        poses,
        visible: Some(vec![
            vec![true, true, true],
            vec![true, true, true],
            vec![true, false, true],
        ]),
        weights: Some(vec![vec![0.0; 3], vec![0.0, 0.0, 0.5], vec![0.0, 0.0, 1.0]]),
    };
    let mut out = Vec::new();
    write_animated_glb(&mut out, &anim).unwrap();
    out
}

#[test]
fn the_gltf_crate_reads_the_nodes_meshes_and_channels_back() {
    let bytes = glb_bytes();
    let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
    assert_eq!(doc.nodes().count(), 3);
    // the two rigid tetrahedra share a mesh; the morphing one has its own
    assert_eq!(doc.meshes().count(), 2);
    let anim = doc.animations().next().unwrap();
    assert_eq!(anim.channels().count(), 10);
    for ch in anim.channels() {
        let reader = ch.reader(|b| Some(&buffers[b.index()]));
        let times: Vec<f32> = reader.read_inputs().unwrap().collect();
        assert_eq!(times, vec![0.0, 0.5, 1.0]);
        let node = ch.target().node().index();
        match reader.read_outputs().unwrap() {
            gltf::animation::util::ReadOutputs::Translations(t) => {
                let t: Vec<[f32; 3]> = t.collect();
                assert_eq!(t[2], [2.0 * node as f32, -1.0, 0.0]);
            }
            gltf::animation::util::ReadOutputs::Rotations(r) => {
                let r: Vec<[f32; 4]> = r.into_f32().collect();
                let want = DQuat::from_rotation_y(0.8);
                assert!(
                    (r[2][1] - want.y as f32).abs() < 1e-6
                        && (r[2][3] - want.w as f32).abs() < 1e-6
                );
            }
            gltf::animation::util::ReadOutputs::Scales(s) => {
                let s: Vec<[f32; 3]> = s.collect();
                assert_eq!(s[2], [f32::from(node != 1); 3]);
            }
            gltf::animation::util::ReadOutputs::MorphTargetWeights(w) => {
                assert_eq!(node, 2);
                let w: Vec<f32> = w.into_f32().collect();
                assert_eq!(w, vec![0.0, 0.5, 1.0]);
            }
        }
    }
    // flat shading: 4 triangles, 12 corners, unit normals
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    let normals: Vec<[f32; 3]> = reader.read_normals().unwrap().collect();
    assert_eq!(normals.len(), 12);
    assert!(normals
        .iter()
        .all(|n| ((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) - 1.0).abs() < 1e-6));
    // the morph target: every corner's displacement to twice its position
    let morph = doc.meshes().nth(1).unwrap().primitives().next().unwrap();
    let reader = morph.reader(|b| Some(&buffers[b.index()]));
    let base: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
    let (positions, _, _) = reader.read_morph_targets().next().unwrap();
    let delta: Vec<[f32; 3]> = positions.unwrap().collect();
    assert_eq!(delta, base);
}

#[test]
fn bad_animations_are_refused() {
    let (v, t) = tet();
    let node = RigidNode {
        name: "c".into(),
        vertices: &v,
        triangles: &t,
        morph: None,
    };
    let still = vec![(DQuat::IDENTITY, DVec3::ZERO)];
    let mut anim = RigidAnimation {
        nodes: vec![node.clone()],
        times: vec![0.0, 0.0],
        poses: vec![still.clone(), still.clone()],
        visible: None,
        weights: None,
    };
    let e = write_animated_glb(Vec::new(), &anim).unwrap_err();
    assert!(e.to_string().contains("increase"), "{e}");
    anim.times = vec![0.0, 1.0];
    anim.poses.pop();
    assert!(write_animated_glb(Vec::new(), &anim).is_err());
    let bad = [[0, 1, 7]];
    anim.poses.push(still);
    anim.nodes[0].triangles = &bad;
    let e = write_animated_glb(Vec::new(), &anim).unwrap_err();
    assert!(e.to_string().contains("missing vertex"), "{e}");
    anim.nodes[0].triangles = &t;
    let short = [DVec3::ZERO];
    anim.nodes[0].morph = Some(&short);
    let e = write_animated_glb(Vec::new(), &anim).unwrap_err();
    assert!(e.to_string().contains("morph positions"), "{e}");
    anim.nodes[0].morph = None;
    anim.weights = Some(vec![vec![0.0], vec![1.5]]);
    let e = write_animated_glb(Vec::new(), &anim).unwrap_err();
    assert!(e.to_string().contains("outside [0, 1]"), "{e}");
}

/// Where `.ci/run` installs the validator: `$VCVT_GLTF_VALIDATOR`, else
/// `target/node/node_modules` of the workspace.
fn validator_dir() -> PathBuf {
    std::env::var_os("VCVT_GLTF_VALIDATOR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../target/node/node_modules"
            ))
        })
}

#[test]
fn the_khronos_validator_finds_no_error() {
    let dir = validator_dir();
    let node_ok = Command::new("node")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !node_ok || !dir.join("gltf-validator").is_dir() {
        test_skip::skip_or_fail(
            "gltf-validator",
            &format!(
                "node or the npm package gltf-validator in {} is missing",
                dir.display()
            ),
        );
        return;
    }
    let file = std::env::temp_dir().join(format!("vcvt-glb-{}.glb", std::process::id()));
    std::fs::write(&file, glb_bytes()).unwrap();
    let script = "const v = require('gltf-validator'); const fs = require('fs');\
        v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[1])))\
        .then(r => { console.log(JSON.stringify(r.issues)); })\
        .catch(e => { console.error(e); process.exit(1); });";
    let out = Command::new("node")
        .env("NODE_PATH", &dir)
        .args(["-e", script])
        .arg(&file)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&file);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let issues: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(issues["numErrors"], 0, "{issues:#}");
    assert_eq!(issues["numWarnings"], 0, "{issues:#}");
}
