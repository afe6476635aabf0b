//! Skinned sequences: samplers, linear blend skinning, material points, the fixtures and the
//! Fox.

use animate::skin::sample::{sample_rotation, sample_vec3, slerp, Interpolation};
use animate::skin::{bar_joint_angle, BarSpec, Bone, Pose, SkinError, Skinned};
use animate::Rigid;
use geometry::mesh::{sample_inside, validate, Inside};
use geometry::TriMesh;
use glam::{DQuat, DVec3};
use std::error::Error as _;
use std::path::PathBuf;
use std::sync::Arc;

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

/// A file of the workspace's `fixtures/`.
fn fixture(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures")).join(name)
}

fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
    (a - b).length() <= tol
}

#[test]
fn linear_step_and_hold() {
    let times = [1.0, 2.0, 4.0];
    let v = [
        DVec3::ZERO,
        DVec3::new(2.0, 0.0, -2.0),
        DVec3::new(2.0, 4.0, 0.0),
    ];
    let lin = |t| sample_vec3(Interpolation::Linear, &times, &v, t).unwrap();
    assert_eq!(lin(1.5), DVec3::new(1.0, 0.0, -1.0));
    assert_eq!(lin(3.0), DVec3::new(2.0, 2.0, -1.0));
    let step = |t| sample_vec3(Interpolation::Step, &times, &v, t).unwrap();
    assert_eq!(step(1.99), v[0]);
    assert_eq!(step(2.0), v[1]);
    assert_eq!(step(3.9), v[1]);
    // hold outside the keys, for every interpolation
    for interp in [Interpolation::Linear, Interpolation::Step] {
        assert_eq!(sample_vec3(interp, &times, &v, -5.0), Some(v[0]));
        assert_eq!(sample_vec3(interp, &times, &v, 9.0), Some(v[2]));
    }
    assert_eq!(sample_vec3(Interpolation::Linear, &times, &[], 1.0), None);
}

#[test]
fn cubic_spline_against_hand_computed_hermite() {
    // keys at 0 and 2 (dt = 2): values 0 and 1 (x), out-tangent of key 0: 1, in-tangent of key
    // 1: 3. At u = 1/2: h00 = 1/2, h10 = 1/8, h01 = 1/2, h11 = -1/8, tangents scaled by dt:
    // 0.5 * 0 + 0.125 * 2 + 0.5 * 1 - 0.125 * 6 = 0.
    // At u = 1/4 (t = 0.5): h00 = 27/32, h10 = 9/64, h01 = 5/32, h11 = -3/64:
    // 9/64 * 2 + 5/32 - 3/64 * 6 = 18/64 + 10/64 - 18/64 = 10/64.
    let times = [0.0, 2.0];
    let x = DVec3::X;
    let v = [x * 7.0, DVec3::ZERO, x, x * 3.0, x, x * -9.0];
    let s = |t| sample_vec3(Interpolation::CubicSpline, &times, &v, t).unwrap();
    assert!(close(s(1.0), DVec3::ZERO, 1e-15), "{}", s(1.0));
    assert!(close(s(0.5), x * (10.0 / 64.0), 1e-15), "{}", s(0.5));
    // the values at and beyond the keys (not the tangents)
    assert_eq!(s(0.0), DVec3::ZERO);
    assert_eq!(s(-1.0), DVec3::ZERO);
    assert_eq!(s(2.0), x);
    assert_eq!(s(7.0), x);
    // rotations normalized after the spline
    let q = [
        DQuat::IDENTITY * 0.0,
        DQuat::IDENTITY,
        DQuat::IDENTITY * 0.0,
        DQuat::IDENTITY * 0.0,
        DQuat::from_rotation_z(1.0),
        DQuat::IDENTITY * 0.0,
    ];
    let r = sample_rotation(Interpolation::CubicSpline, &times, &q, 1.0).unwrap();
    assert!((r.length() - 1.0).abs() < 1e-15);
    // no tangents: the Hermite blend of the two values, h01 = 1/2: half the angle
    assert!((r - DQuat::from_rotation_z(0.5)).length() < 1e-15, "{r}");
}

#[test]
fn slerp_at_the_midpoint_and_the_shorter_arc() {
    let a = DQuat::IDENTITY;
    let b = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
    let m = slerp(a, b, 0.5);
    assert!(m.angle_between(DQuat::from_rotation_z(std::f64::consts::FRAC_PI_4)) < 1e-14);
    // -b is the same rotation: slerp takes the shorter arc
    let m2 = slerp(a, -b, 0.5);
    assert!(m2.angle_between(m) < 1e-14);
    // linear interpolation of the same keys differs from slerp away from the ends
    let times = [0.0, 1.0];
    let q = sample_rotation(Interpolation::Linear, &times, &[a, b], 0.25).unwrap();
    let expect = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_8);
    assert!(q.angle_between(expect) < 1e-14, "{q}");
}

/// A one-bone rig of `mesh` moved by `motion` at every time.
fn one_bone(mesh: TriMesh, motion: Rigid) -> Skinned {
    let bones = vec![Bone {
        parent: None,
        head: DVec3::new(0.1, 0.2, 0.3),
        tail: DVec3::new(0.5, 0.2, 0.3),
    }];
    let pose: Pose = Arc::new(move |t: f64| {
        vec![Rigid::new(
            DQuat::from_scaled_axis(motion.rot.to_scaled_axis() * t),
            motion.trans * t,
        )]
    });
    Skinned::rigged(mesh, bones, "move", 1.0, pose).unwrap()
}

#[test]
fn one_bone_skinning_is_rigid() {
    let mesh = TriMesh::icosphere(2, 1.0);
    let motion = Rigid::new(
        DQuat::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 0.9),
        DVec3::new(0.3, -1.0, 2.0),
    );
    let s = one_bone(mesh, motion);
    let head = DVec3::new(0.1, 0.2, 0.3);
    let m = s.surface(1.0);
    for (p, &x) in m.vertices.iter().zip(&s.rest().vertices) {
        // about the head: head + R (x - head) + t
        let want = head + motion.rot * (x - head) + motion.trans;
        assert!(close(*p, want, 1e-13), "{p} vs {want}");
    }
    let (_, r) = validate(m).unwrap();
    assert!((r.volume - s.rest().volume()).abs() < 1e-12 * r.volume);
}

#[test]
fn material_surface_vertices_follow_the_surface() {
    let s = Skinned::procedural_bar(BarSpec::default()).unwrap();
    let t0 = 0.3;
    let points = s.surface(t0).vertices;
    let mat = s.carry(t0, &points);
    for t in [0.0, 0.3, 0.5, 0.77, 1.0] {
        let surf = s.surface(t);
        let moved = mat.at(&s, t);
        let err = surf
            .vertices
            .iter()
            .zip(&moved)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max);
        assert!(err < 1e-13, "t {t}: vertices off by {err}");
    }
}

/// The distance from `p` to the surface `m`.
fn distance_to(m: &TriMesh, p: DVec3) -> f64 {
    m.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.vertices[i as usize]);
            (geometry::surface::closest_point_on_triangle(p, a, b, c) - p).length()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn bar_interior_paths_are_continuous_and_inside() {
    let spec = BarSpec::default();
    let s = Skinned::procedural_bar(spec).unwrap();
    let t0 = 0.25;
    let (posed, _) = validate(s.surface(t0)).unwrap();
    let points = sample_inside(&posed, 400, 7);
    let mat = s.carry(t0, &points);
    // at t0 the points are where they were given
    let back = mat.at(&s, t0);
    let err = points
        .iter()
        .zip(&back)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(err < 1e-13, "{err}");
    let steps = 50;
    let mut prev = mat.at(&s, 0.0);
    let mut largest_step: f64 = 0.0;
    let mut worst: f64 = 0.0;
    for k in 0..=steps {
        let t = spec.duration * k as f64 / steps as f64;
        let now = mat.at(&s, t);
        for (a, b) in prev.iter().zip(&now) {
            largest_step = largest_step.max((*a - *b).length());
        }
        prev = now.clone();
        let surf = s.surface(t);
        let inside = Inside::new(&surf);
        let outside: Vec<DVec3> = now
            .iter()
            .copied()
            .filter(|&p| !inside.contains(p))
            .collect();
        let depth = outside
            .iter()
            .map(|&p| distance_to(&surf, p))
            .fold(0.0, f64::max);
        worst = worst.max(depth);
        assert!(
            depth <= 0.02 * spec.half_width,
            "t {t}: {} of {} points outside, up to {depth}",
            outside.len(),
            now.len()
        );
    }
    // the tip moves at most (length / 2) * (max angle rate) ~ 2 * pi/3 * pi a second: a step
    // of 1/50 s moves a point by at most ~0.09
    let bound = spec.length / 2.0 * spec.max_angle * std::f64::consts::PI / steps as f64;
    assert!(largest_step <= bound, "{largest_step} > {bound}");
    println!(
        "bar: largest step of an interior point {largest_step:.4} (bound {bound:.4}); \
         farthest outside the posed bar {worst:.2e} (half width {})",
        spec.half_width
    );
}

#[test]
fn bar_frames_are_valid_and_the_angle_is_the_spec() {
    let spec = BarSpec::default();
    let s = Skinned::procedural_bar(spec).unwrap();
    assert_eq!(s.animations(), ["bend"]);
    assert_eq!(s.duration(), spec.duration);
    let v0 = s.rest().volume();
    for k in 0..=10 {
        let t = k as f64 / 10.0;
        let (_, r) = validate(s.surface(t)).unwrap();
        println!("bar t {t}: volume / rest {:.4}", r.volume / v0);
    }
    // the tip's axis point turns by the joint angle about the middle
    let tip = DVec3::new(spec.length / 2.0, 0.0, 0.0);
    let m = s.carry(0.0, &[tip]);
    let t = 0.4;
    let a = bar_joint_angle(&spec, t);
    let want = DQuat::from_rotation_z(a) * tip;
    let got = m.at(&s, t)[0];
    assert!(close(got, want, 1e-3), "{got} vs {want}");
}

#[test]
fn gltf_fixture_bend_and_hold() {
    let path = fixture("skinned-bar.gltf");
    let s = Skinned::from_gltf(&path, None).unwrap();
    assert_eq!(s.animations(), ["Bend", "Hold"]);
    assert_eq!(s.animation(), "Bend");
    assert_eq!(s.duration(), 1.0);
    assert_eq!(s.rest().vertices.len(), 36);
    let elbow = DVec3::new(2.0, 0.0, 0.0);
    let far = |s: &Skinned| {
        s.rest()
            .vertices
            .iter()
            .position(|v| *v == DVec3::new(4.0, 0.5, 0.5))
            .unwrap()
    };
    let k = far(&s);
    let turned = |deg: f64| {
        elbow + DQuat::from_rotation_z(deg.to_radians()) * (DVec3::new(4.0, 0.5, 0.5) - elbow)
    };
    // LINEAR: slerp from 0 to 45 degrees: 22.5 at t = 0.5; held after the last key
    for (t, deg) in [
        (0.0, 0.0),
        (0.5, 22.5),
        (1.0, 45.0),
        (3.0, 45.0),
        (-1.0, 0.0),
    ] {
        let p = s.surface(t).vertices[k];
        assert!(close(p, turned(deg), 1e-6), "t {t}: {p} vs {}", turned(deg));
    }
    let h = Skinned::from_gltf(&path, Some("Hold")).unwrap();
    assert_eq!(h.animation(), "Hold");
    let k = far(&h);
    for (t, deg) in [(0.25, 0.0), (0.49, 0.0), (0.5, 20.0), (2.0, 20.0)] {
        let p = h.surface(t).vertices[k];
        assert!(close(p, turned(deg), 1e-6), "t {t}: {p} vs {}", turned(deg));
    }
    for t in [0.0, 0.5, 1.0] {
        validate(s.surface(t)).unwrap();
    }
}

#[test]
fn gltf_bad_inputs_name_the_problem() {
    let cube = fixture("static-cube.gltf");
    let e = Skinned::from_gltf(&cube, None).unwrap_err();
    assert!(matches!(e, SkinError::NoSkin { .. }), "{e:?}");
    assert!(
        e.to_string().contains("static-cube.gltf: has no skin"),
        "{e}"
    );

    let bar = fixture("skinned-bar.gltf");
    let e = Skinned::from_gltf(&bar, Some("Run")).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, SkinError::UnknownAnimation { .. }), "{e:?}");
    assert!(
        msg.contains("no animation named 'Run'") && msg.contains("'Bend', 'Hold'"),
        "{msg}"
    );

    // the bar without its animations
    let text = std::fs::read_to_string(&bar).unwrap();
    let (a, b) = (
        text.find("\"animations\"").unwrap(),
        text.find("\"accessors\"").unwrap(),
    );
    let dir = std::env::temp_dir().join(format!("animate-skin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let still = dir.join("still-bar.gltf");
    std::fs::write(&still, format!("{}{}", &text[..a], &text[b..])).unwrap();
    let e = Skinned::from_gltf(&still, None).unwrap_err();
    assert!(matches!(e, SkinError::NoAnimation { .. }), "{e:?}");
    assert!(
        e.to_string().ends_with("still-bar.gltf: has no animation"),
        "{e}"
    );

    // a file that is not there: the mesh error, kept as the source
    let e = Skinned::from_gltf(&dir.join("absent.glb"), None).unwrap_err();
    assert!(
        matches!(e, SkinError::Mesh(_)) && e.source().is_some(),
        "{e:?}"
    );
    assert!(e.to_string().contains("absent.glb"), "{e}");

    // an open surface: the cap at x = 0 removed (its 6 indices zeroed into degenerate
    // triangles is not possible in base64, so cut the bar open by rigging an open mesh)
    let open = TriMesh {
        vertices: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
        triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3]],
    };
    let bones = vec![Bone {
        parent: None,
        head: DVec3::ZERO,
        tail: DVec3::X,
    }];
    let pose: Pose = Arc::new(|_| Vec::new());
    let e = Skinned::rigged(open, bones, "none", 1.0, pose).unwrap_err();
    assert!(
        matches!(e, SkinError::MergedMesh { .. }) && e.source().is_some(),
        "{e:?}"
    );
    assert!(e.to_string().contains("not closed"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// How deep the surface `m` pushes into itself: the largest distance from a vertex of an
/// intersecting triangle that lies inside the volume bounded by the rest of the surface (the
/// generalized winding number just outside it, along its normal, above 1/2) to the nearest
/// triangle that does not use it; 0 without such a vertex.
fn penetration(m: &TriMesh, pairs: &[[u32; 2]]) -> f64 {
    let mut normal = vec![DVec3::ZERO; m.vertices.len()];
    for t in &m.triangles {
        let [a, b, c] = t.map(|i| m.vertices[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in t {
            normal[i as usize] += n;
        }
    }
    let (lo, hi) = m.bbox();
    let nudge = 1e-6 * (hi - lo).length();
    let inside = Inside::new(m);
    let mut verts: Vec<u32> = pairs
        .iter()
        .flat_map(|p| p.iter().flat_map(|&t| m.triangles[t as usize]))
        .collect();
    verts.sort_unstable();
    verts.dedup();
    let mut depth: f64 = 0.0;
    for v in verts {
        let p = m.vertices[v as usize];
        let q = p + normal[v as usize].normalize_or_zero() * nudge;
        if inside.winding_number(q) > 0.5 {
            let d = m
                .triangles
                .iter()
                .filter(|t| !t.contains(&v))
                .map(|t| {
                    let [a, b, c] = t.map(|i| m.vertices[i as usize]);
                    (geometry::surface::closest_point_on_triangle(p, a, b, c) - p).length()
                })
                .fold(f64::INFINITY, f64::min);
            depth = depth.max(d);
        }
    }
    depth
}

/// One posed frame: its volume, its intersecting triangle pairs and how deep they go.
struct Frame {
    volume: f64,
    pairs: usize,
    depth: f64,
}

/// The Fox's frames at 30 frames a second over `name`, each validated (any error but a
/// self-intersection fails).
fn fox_frames(path: &std::path::Path, name: &str) -> Vec<Frame> {
    let s = Skinned::from_gltf(path, Some(name)).unwrap();
    let frames = (s.duration() * 30.0).floor() as usize;
    (0..=frames)
        .map(|k| {
            let m = s.surface(k as f64 / 30.0);
            let pairs = geometry::mesh::self_intersections(&m, usize::MAX);
            let frame = Frame {
                volume: m.volume(),
                pairs: pairs.len(),
                depth: penetration(&m, &pairs),
            };
            match validate(m) {
                Ok(_) => assert_eq!(frame.pairs, 0),
                Err(geometry::MeshError::SelfIntersection { .. }) => assert!(frame.pairs > 0),
                Err(e) => panic!("{name} frame {k}: {e}"),
            }
            frame
        })
        .collect()
}

#[test]
fn fox_loads_closed_and_its_frames() {
    let Some(path) = fox() else { return };
    let s = Skinned::from_gltf(&path, None).unwrap();
    let r = s.rest();
    let (lo, hi) = r.bbox();
    let merge = s.merge_report();
    println!(
        "Fox: {} vertices ({} in the file), {} triangles after merging, bbox size {:?}",
        r.vertices.len(),
        merge.input_vertices,
        r.triangles.len(),
        hi - lo
    );
    println!("Fox merge: {merge:?}");
    assert_eq!(merge.disagreeing_groups, 0, "{merge:?}");
    let (_, report) = validate(r.clone()).unwrap();
    assert_eq!(report.components, 1);
    assert_eq!(s.animations(), ["Survey", "Walk", "Run"]);
    for name in s.animations() {
        let a = Skinned::from_gltf(&path, Some(name)).unwrap();
        println!("Fox {name}: {:.4} s", a.duration());
        assert!(a.duration() > 0.0);
    }
    let diag = (hi - lo).length();
    for name in ["Run", "Walk", "Survey"] {
        let frames = fox_frames(&path, name);
        let (vlo, vhi) = frames.iter().fold((f64::INFINITY, 0.0f64), |(a, b), f| {
            (a.min(f.volume), b.max(f.volume))
        });
        let bad: Vec<(usize, usize, f64)> = frames
            .iter()
            .enumerate()
            .filter(|(_, f)| f.pairs > 0)
            .map(|(k, f)| (k, f.pairs, f.depth))
            .collect();
        let deepest = bad.iter().map(|b| b.2).fold(0.0, f64::max);
        println!(
            "Fox {name}: {} frames at 30 fps, volume {vlo:.1} .. {vhi:.1} (rest {:.1}, \
             {:.3} .. {:.3} of it); {} frames self-intersect, deepest {deepest:.3} \
             ({:.4} of the bounding-box diagonal {diag:.1})",
            frames.len(),
            r.volume(),
            vlo / r.volume(),
            vhi / r.volume(),
            bad.len(),
            deepest / diag
        );
        println!("Fox {name} (frame, intersecting pairs, depth): {bad:.3?}");
        assert!(vlo > 0.8 * r.volume() && vhi < 1.2 * r.volume());
    }
}

/// A file of `../shared/models`, or a printed skip.
fn shared_model(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/models"
    ))
    .join(name);
    if p.exists() {
        Some(p)
    } else {
        test_skip::skip_or_fail("shared", &format!("{} is absent", p.display()));
        None
    }
}

#[test]
fn shared_model_with_procedural_bones() {
    for name in ["spot.obj", "homer.obj"] {
        let Some(path) = shared_model(name) else {
            return;
        };
        let (mesh, _) = mesh_io::load_validated(&path).unwrap();
        let s = Skinned::bending(mesh, 30f64.to_radians(), 1.0).unwrap();
        let v0 = s.rest().volume();
        let mut bad = Vec::new();
        let mut vol = (f64::INFINITY, 0.0f64);
        for k in 0..=10 {
            let m = s.surface(k as f64 / 10.0);
            vol = (vol.0.min(m.volume() / v0), vol.1.max(m.volume() / v0));
            let pairs = geometry::mesh::self_intersections(&m, usize::MAX).len();
            if pairs > 0 {
                bad.push((k, pairs));
            } else {
                validate(m).unwrap();
            }
        }
        println!("{name} bent 30 degrees: volume / rest {:.4} .. {:.4}; self-intersecting (tenth, pairs): {bad:?}", vol.0, vol.1);
        assert!(bad.is_empty() && vol.0 > 0.9, "{name}");
    }
}

/// A frame that intersects itself: a small box driven by its own bone into a big one. An
/// interior point of the big box next to the small box's buried face follows the big box (the
/// closest triangle that bounds the volume); a point on the buried face itself follows its own
/// triangle, the small box.
#[test]
fn interior_points_ignore_buried_triangles() {
    let a = TriMesh::cube(DVec3::ZERO, DVec3::splat(2.0));
    let b = TriMesh::cube(DVec3::new(20.0, 0.5, 0.5), DVec3::new(21.0, 1.5, 1.5));
    let mesh = TriMesh::concat(&[&a, &b]);
    let bones = vec![
        Bone {
            parent: None,
            head: DVec3::new(0.2, 1.0, 1.0),
            tail: DVec3::new(1.8, 1.0, 1.0),
        },
        Bone {
            parent: None,
            head: DVec3::new(20.1, 1.0, 1.0),
            tail: DVec3::new(20.9, 1.0, 1.0),
        },
    ];
    // the small box slides along -x by 19 a second: at t = 1 it sits in [1, 2] x ...
    let pose: Pose = Arc::new(|t: f64| {
        vec![
            Rigid::IDENTITY,
            Rigid::new(DQuat::IDENTITY, DVec3::new(-19.0 * t, 0.0, 0.0)),
        ]
    });
    let s = Skinned::rigged(mesh, bones, "slide", 2.0, pose).unwrap();
    let posed = s.surface(1.0);
    assert!(!geometry::mesh::self_intersections(&posed, 1).is_empty());
    let interior = DVec3::new(0.9, 1.0, 1.0); // 0.1 from the buried face x = 1
                                              // on it (the small box's first corner and its opposite on that face: the blend of the
                                              // distance weights leaves the face a little off x = 1)
    let buried = posed.vertices[8] * 0.4 + posed.vertices[14] * 0.6;
    let moved = s.carry(1.0, &[interior, buried]).at(&s, 1.5);
    assert!(moved[0].distance(interior) < 1e-3, "interior: {}", moved[0]);
    let with_small = buried + DVec3::new(-9.5, 0.0, 0.0);
    assert!(moved[1].distance(with_small) < 1e-3, "buried: {}", moved[1]);
}
