//! The CGAL Delaunay-refinement peer of thesis chapter 5 ("CGAL (10 it.)", 5.3.1.1): CGAL 5.5
//! Mesh_3 on an implicit shape, refinement without perturbation or exudation, then exactly 10
//! Lloyd iterations, as `../shared/anchors/cgal_mesh3.cpp` times it; the mesh is exported by
//! `xtask/cpp/cgal_mesh3_export.cpp` and read back into a [`CgalMesh`].
//!
//! Also the quality measures of thesis 5.3.4 for any tetrahedral mesh with its boundary
//! triangles ([`mesh_quality`]: means of VQ1–VQ4 and SQ1–SQ4) and the surface accuracy of its
//! boundary against the implicit surface ([`surface_accuracy`]: Dmean, Drmse, Nmean, Nrmse of
//! thesis 5.3.3), used for CGAL's meshes and for the CVT's dual tetrahedralisation
//! ([`implicit_clip::dual`]).

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::Duration;

use glam::DVec3;
use regularity::quality::{tet_mesh_quality, tri_mesh_quality};
use regularity::surface::{accuracy, Accuracy, Surface, TriSurface};

use crate::harness::{newer, target_dir, Result};

/// The source of the exporter, relative to the workspace root.
pub const SOURCE: &str = "xtask/cpp/cgal_mesh3_export.cpp";

/// What to install when the C++ toolchain or CGAL is missing.
pub const INSTALL_HINT: &str = "apt-get install libcgal-dev libgmp-dev libmpfr-dev g++";

/// An implicit shape the exporter knows (`f < 0` inside).
#[derive(Clone, Debug, PartialEq)]
pub enum CgalShape {
    /// `|x| - r`.
    Sphere {
        /// Radius.
        r: f64,
    },
    /// `|(sqrt(x^2 + y^2) - big_r, z)| - r`, about the `z` axis.
    Torus {
        /// Major radius.
        big_r: f64,
        /// Minor (tube) radius, `< big_r`.
        r: f64,
    },
    /// The signed distance of the box `[-half, half]` (no sharp-feature protection: CGAL
    /// rounds its edges).
    Box {
        /// Half side lengths.
        half: DVec3,
    },
    /// A scalar grid written by [`write_grid`], interpolated trilinearly (positive outside it).
    Grid(PathBuf),
}

impl CgalShape {
    /// The exporter's shape arguments.
    pub fn args(&self) -> Vec<String> {
        match self {
            CgalShape::Sphere { r } => vec!["sphere".into(), r.to_string()],
            CgalShape::Torus { big_r, r } => vec!["torus".into(), big_r.to_string(), r.to_string()],
            CgalShape::Box { half } => vec![
                "box".into(),
                half.x.to_string(),
                half.y.to_string(),
                half.z.to_string(),
            ],
            CgalShape::Grid(p) => vec!["grid".into(), p.display().to_string()],
        }
    }
}

/// Mesh_3 criteria and the optimisation, as the anchor sets them from one size.
#[derive(Clone, Debug, PartialEq)]
pub struct Criteria {
    /// `cell_size`: the largest circumradius of a tetrahedron.
    pub cell_size: f64,
    /// `facet_size`; `None`: `cell_size` (the anchor's choice).
    pub facet_size: Option<f64>,
    /// `facet_distance`; `None`: `cell_size / 10` (the anchor's choice).
    pub facet_distance: Option<f64>,
    /// `facet_angle` in degrees (30).
    pub facet_angle: f64,
    /// `cell_radius_edge_ratio` (3).
    pub radius_edge: f64,
    /// Lloyd iterations after the refinement (10: "CGAL (10 it.)").
    pub lloyd: u32,
    /// CGAL's default random seed (0).
    pub seed: u32,
}

impl Criteria {
    /// The anchor's criteria for `cell_size`, 10 Lloyd iterations.
    pub fn new(cell_size: f64) -> Criteria {
        Criteria {
            cell_size,
            facet_size: None,
            facet_distance: None,
            facet_angle: 30.0,
            radius_edge: 3.0,
            lloyd: 10,
            seed: 0,
        }
    }

    /// Thesis 5.3.1.1: the targeted circumradius is `sqrt(3) / 2` times the Marching Cubes
    /// cube edge `cube_edge` (the cube's circumradius).
    pub fn from_mc_cube_edge(cube_edge: f64) -> Criteria {
        Criteria::new(0.5 * 3f64.sqrt() * cube_edge)
    }

    /// The exporter's option arguments.
    pub fn args(&self) -> Vec<String> {
        let mut a = vec![
            "--cell-size".to_string(),
            self.cell_size.to_string(),
            "--facet-angle".into(),
            self.facet_angle.to_string(),
            "--radius-edge".into(),
            self.radius_edge.to_string(),
            "--lloyd".into(),
            self.lloyd.to_string(),
            "--seed".into(),
            self.seed.to_string(),
        ];
        if let Some(s) = self.facet_size {
            a.extend(["--facet-size".into(), s.to_string()]);
        }
        if let Some(d) = self.facet_distance {
            a.extend(["--facet-distance".into(), d.to_string()]);
        }
        a
    }
}

/// A Mesh_3 result: the cells of the complex and their boundary.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CgalMesh {
    /// The vertices of the complex's cells.
    pub vertices: Vec<DVec3>,
    /// The cells in the complex, positively oriented (`det(b - a, c - a, d - a) > 0`).
    pub tets: Vec<[u32; 4]>,
    /// The faces of complex cells whose neighbour is outside the complex, counter-clockwise
    /// seen from outside.
    pub boundary: Vec<[u32; 3]>,
    /// Wall seconds of `make_mesh_3` (refinement, no perturbation, no exudation).
    pub refine_s: f64,
    /// Wall seconds of `lloyd_optimize_mesh_3`.
    pub lloyd_s: f64,
    /// CGAL's version string.
    pub cgal_version: String,
    /// CGAL's own count of surface facets (`number_of_facets_in_complex`), for comparison with
    /// `boundary.len()`.
    pub facets_in_complex: usize,
}

/// `None` when `g++` compiles against CGAL, GMP and MPFR headers; otherwise what is missing,
/// with [`INSTALL_HINT`].
pub fn toolchain_missing() -> Option<String> {
    let child = Command::new("g++")
        .args(["-std=c++17", "-x", "c++", "-E", "-o", "/dev/null", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => return Some(format!("g++ not found ({e}): {INSTALL_HINT}")),
    };
    if let Some(mut i) = child.stdin.take() {
        let _ = i.write_all(b"#include <CGAL/version.h>\n#include <gmp.h>\n#include <mpfr.h>\n");
    }
    match child.wait_with_output() {
        Ok(o) if o.status.success() => None,
        Ok(o) => Some(format!(
            "g++ cannot find the CGAL/GMP/MPFR headers ({}): {INSTALL_HINT}",
            crate::harness::first_line(&String::from_utf8_lossy(&o.stderr))
        )),
        Err(e) => Some(format!("g++ failed ({e}): {INSTALL_HINT}")),
    }
}

static BUILD: Mutex<()> = Mutex::new(());

/// The exporter's binary: `target/cgal/cgal_mesh3_export` (under `$CARGO_TARGET_DIR` if set),
/// built from [`SOURCE`] when it is missing or older than the source (~1.5 min).
pub fn ensure_built(root: &Path) -> Result<PathBuf> {
    let _guard = BUILD.lock().unwrap_or_else(|e| e.into_inner());
    let src = root.join(SOURCE);
    let dir = target_dir(root).join("cgal");
    let bin = dir.join("cgal_mesh3_export");
    if !src.exists() {
        return if bin.exists() {
            Ok(bin)
        } else {
            Err(format!("{} not found", src.display()).into())
        };
    }
    if bin.exists() && !newer(&src, &bin) {
        return Ok(bin);
    }
    if let Some(m) = toolchain_missing() {
        return Err(m.into());
    }
    fs::create_dir_all(&dir)?;
    let tmp = dir.join(format!("cgal_mesh3_export.tmp{}", std::process::id()));
    eprintln!("building {} (CGAL Mesh_3, ~1.5 min) ...", bin.display());
    let mut cc = Command::new("g++");
    cc.args(["-O3", "-DNDEBUG", "-std=c++17"])
        .arg(&src)
        .arg("-o")
        .arg(&tmp)
        .args(["-lgmp", "-lmpfr"]);
    let hint = format!("is CGAL installed? {INSTALL_HINT}");
    crate::harness::compile_peer(&mut cc, &src, &tmp, &bin, &hint)?;
    Ok(bin)
}

/// Meshes `shape` with the exporter `bin`, writing its output to `out` (kept), and parses it.
/// The exporter is killed after `timeout` (`None`: no limit), which is an error naming the
/// limit (thesis 5.3.5.3: CGAL did not finish GARGOYLE and SKULL in 18 hours).
pub fn mesh_with(
    bin: &Path,
    shape: &CgalShape,
    criteria: &Criteria,
    out: &Path,
    timeout: Option<Duration>,
) -> Result<CgalMesh> {
    let mut args = shape.args();
    args.extend(criteria.args());
    args.push("--out".into());
    args.push(out.display().to_string());
    let cwd = out.parent().unwrap_or(Path::new("."));
    let limit = timeout.unwrap_or(Duration::from_secs(u64::MAX / 4));
    let m = crate::measure::run(bin, &args, cwd, limit, false)?;
    if m.timed_out {
        return Err(format!(
            "{} stopped after the {:.0} s limit",
            bin.display(),
            limit.as_secs_f64()
        )
        .into());
    }
    if !m.success() {
        return Err(format!(
            "{} failed ({}): {}",
            bin.display(),
            m.describe_exit(),
            m.stderr.trim()
        )
        .into());
    }
    parse(&fs::read_to_string(out)?)
}

/// Builds the exporter if needed ([`ensure_built`]) and meshes `shape` (killed after
/// `timeout`, see [`mesh_with`]); the output file is a temporary in `target/cgal/`, removed
/// after parsing.
pub fn mesh(
    root: &Path,
    shape: &CgalShape,
    criteria: &Criteria,
    timeout: Option<Duration>,
) -> Result<CgalMesh> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let bin = ensure_built(root)?;
    let out = bin.with_file_name(format!(
        "mesh-{}-{}.txt",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let r = mesh_with(&bin, shape, criteria, &out, timeout);
    let _ = fs::remove_file(&out);
    r
}

/// Parses the exporter's output (format in [`SOURCE`]'s header), checking counts and indices.
pub fn parse(text: &str) -> Result<CgalMesh> {
    let lines: Vec<&str> = text.lines().collect();
    let mut pos = 0;
    let mut m = CgalMesh::default();
    let mut next = |what: &str| -> Result<(usize, &str)> {
        let l = lines
            .get(pos)
            .ok_or_else(|| format!("cgal_mesh3_export output ends before {what}"))?;
        pos += 1;
        Ok((pos, l.trim()))
    };
    let (_, head) = next("the header")?;
    if head != "cgal_mesh3_export 1" {
        return Err(format!("not a cgal_mesh3_export 1 file (first line '{head}')").into());
    }
    fn nums<T: std::str::FromStr>(l: &str, n: usize, at: usize) -> Result<Vec<T>> {
        let v: Vec<T> = l
            .split_whitespace()
            .map(|w| w.parse::<T>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| format!("line {at}: bad numbers '{l}'"))?;
        if v.len() != n {
            return Err(format!("line {at}: {n} numbers expected, got '{l}'").into());
        }
        Ok(v)
    }
    let keyed = |(at, l): (usize, &str), key: &str| -> Result<String> {
        l.strip_prefix(key)
            .and_then(|r| r.strip_prefix(' '))
            .map(|r| r.trim().to_string())
            .ok_or_else(|| format!("line {at}: '{key} ...' expected, got '{l}'").into())
    };
    let count = |l: (usize, &str), key: &str| -> Result<usize> {
        let at = l.0;
        keyed(l, key)?
            .parse()
            .map_err(|_| format!("line {at}: bad {key} count").into())
    };
    let float = |l: (usize, &str), key: &str| -> Result<f64> {
        let at = l.0;
        keyed(l, key)?
            .parse()
            .map_err(|_| format!("line {at}: bad {key}").into())
    };
    m.cgal_version = keyed(next("cgal_version")?, "cgal_version")?;
    m.refine_s = float(next("refine_s")?, "refine_s")?;
    m.lloyd_s = float(next("lloyd_s")?, "lloyd_s")?;
    let _rc = keyed(next("lloyd_rc")?, "lloyd_rc")?;
    m.facets_in_complex = count(next("facets_in_complex")?, "facets_in_complex")?;
    let nv = count(next("vertices")?, "vertices")?;
    for _ in 0..nv {
        let (at, l) = next("a vertex")?;
        let v = nums::<f64>(l, 3, at)?;
        m.vertices.push(DVec3::new(v[0], v[1], v[2]));
    }
    let check = |v: &[u32], at: usize| -> Result<()> {
        match v.iter().find(|&&i| i as usize >= nv) {
            Some(i) => Err(format!("line {at}: vertex {i} of {nv}").into()),
            None => Ok(()),
        }
    };
    let nt = count(next("tets")?, "tets")?;
    for _ in 0..nt {
        let (at, l) = next("a tet")?;
        let v = nums::<u32>(l, 4, at)?;
        check(&v, at)?;
        m.tets.push([v[0], v[1], v[2], v[3]]);
    }
    let nb = count(next("boundary")?, "boundary")?;
    for _ in 0..nb {
        let (at, l) = next("a boundary triangle")?;
        let v = nums::<u32>(l, 3, at)?;
        check(&v, at)?;
        m.boundary.push([v[0], v[1], v[2]]);
    }
    let (at, end) = next("end")?;
    if end != "end" {
        return Err(format!("line {at}: 'end' expected, got '{end}'").into());
    }
    Ok(m)
}

/// Writes `f` tabulated on an `n[0] x n[1] x n[2]` grid spanning `[lo, hi]` in the exporter's
/// `grid` format (little endian: `u64` nx ny nz, `f64` origin, `f64` spacing, then the values,
/// `x` fastest), so that any implicit can be meshed by CGAL ([`CgalShape::Grid`]). `f` should
/// be positive on the grid's boundary.
pub fn write_grid(
    path: &Path,
    n: [usize; 3],
    lo: DVec3,
    hi: DVec3,
    f: impl Fn(DVec3) -> f64,
) -> Result<()> {
    if n.iter().any(|&k| k < 2) || !(lo.cmplt(hi).all() && lo.is_finite() && hi.is_finite()) {
        return Err(
            format!("write_grid: need n >= 2 per axis and lo < hi, got {n:?} {lo} {hi}").into(),
        );
    }
    let d = (hi - lo) / DVec3::new(n[0] as f64 - 1.0, n[1] as f64 - 1.0, n[2] as f64 - 1.0);
    let mut buf = Vec::with_capacity(72 + 8 * n[0] * n[1] * n[2]);
    for k in n {
        buf.extend_from_slice(&(k as u64).to_le_bytes());
    }
    for x in lo.to_array().into_iter().chain(d.to_array()) {
        buf.extend_from_slice(&x.to_le_bytes());
    }
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let p = lo + d * DVec3::new(i as f64, j as f64, k as f64);
                buf.extend_from_slice(&f(p).to_le_bytes());
            }
        }
    }
    fs::write(path, buf)?;
    Ok(())
}

/// Means of the quality measures of thesis 5.3.4 (Tables 5.2 and 5.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshQuality {
    /// Tetrahedra measured.
    pub tets: usize,
    /// Boundary triangles measured.
    pub triangles: usize,
    /// Means of VQ1 (smallest dihedral angle, degrees), VQ2 (largest), VQ3 (radius ratio),
    /// VQ4 (mesh quality) over the tetrahedra.
    pub vq: [f64; 4],
    /// Means of SQ1 (smallest angle, degrees), SQ2 (largest), SQ3, SQ4 over the boundary
    /// triangles.
    pub sq: [f64; 4],
    /// Smallest VQ1 and largest VQ2 (slivers show here).
    pub vq1_min: f64,
    /// Largest VQ2.
    pub vq2_max: f64,
    /// Elements with an undefined (NaN) measure, left out of the means.
    pub undefined: usize,
}

/// VQ1–VQ4 means over `tets` and SQ1–SQ4 means over `boundary` (indices into `vertices`).
pub fn mesh_quality(
    vertices: &[DVec3],
    tets: &[[u32; 4]],
    boundary: &[[u32; 3]],
) -> Result<MeshQuality> {
    let v = tet_mesh_quality(vertices, tets)?;
    let s = tri_mesh_quality(vertices, boundary)?;
    Ok(MeshQuality {
        tets: tets.len(),
        triangles: boundary.len(),
        vq: v.q.map(|x| x.mean),
        sq: s.q.map(|x| x.mean),
        vq1_min: v.q[0].min,
        vq2_max: v.q[1].max,
        undefined: v
            .q
            .iter()
            .chain(&s.q)
            .map(|x| x.undefined)
            .max()
            .unwrap_or(0),
    })
}

/// Dmean, Drmse, Nmean, Nrmse (thesis 5.3.3) of the boundary triangles against `reference`
/// (e.g. [`regularity::surface::ImplicitSurface::sphere`]), `samples` evaluation points on
/// each surface.
pub fn surface_accuracy(
    vertices: &[DVec3],
    boundary: &[[u32; 3]],
    reference: &dyn Surface,
    samples: usize,
    seed: u64,
) -> Result<Accuracy> {
    let s = TriSurface::new(vertices.to_vec(), boundary.to_vec())?;
    Ok(accuracy(&s, reference, samples, seed)?)
}

/// Sanity numbers of a tetrahedral mesh and its boundary.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshCheck {
    /// Sum of the signed volumes of the tetrahedra.
    pub volume: f64,
    /// Tetrahedra of signed volume `<= 0`.
    pub non_positive: usize,
    /// Undirected boundary edges not in exactly two boundary triangles.
    pub bad_edges: usize,
    /// Directed boundary edges whose reverse is not a boundary edge (inconsistent orientation).
    pub unpaired: usize,
    /// Volume enclosed by the boundary (divergence theorem): equals `volume` when the boundary
    /// is closed and outward.
    pub enclosed: f64,
}

/// Volume, orientation and closedness of a mesh ([`MeshCheck`]).
pub fn check_mesh(vertices: &[DVec3], tets: &[[u32; 4]], boundary: &[[u32; 3]]) -> MeshCheck {
    use std::collections::HashMap;
    let p = |i: u32| vertices[i as usize];
    let mut c = MeshCheck::default();
    for t in tets {
        let s = (p(t[1]) - p(t[0]))
            .cross(p(t[2]) - p(t[0]))
            .dot(p(t[3]) - p(t[0]))
            / 6.0;
        c.volume += s;
        if s <= 0.0 {
            c.non_positive += 1;
        }
    }
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in boundary {
        c.enclosed += p(t[0]).dot(p(t[1]).cross(p(t[2]))) / 6.0;
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    let mut undirected: HashMap<(u32, u32), u32> = HashMap::new();
    for (&(a, b), &n) in &edges {
        *undirected.entry((a.min(b), a.max(b))).or_default() += n;
        if edges.get(&(b, a)) != Some(&n) {
            c.unpaired += 1;
        }
    }
    c.bad_edges = undirected.values().filter(|&&n| n != 2).count();
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::workspace_root;
    use implicit_clip::{clip_implicit, sample_inside, ClipOptions, Implicit};
    use regularity::surface::ImplicitSurface;
    use std::f64::consts::PI;

    fn skip() -> bool {
        if let Some(m) = toolchain_missing() {
            test_skip::skip_or_fail("cgal", &m);
            return true;
        }
        false
    }

    #[test]
    fn parse_rejects_bad_output() {
        let good = "cgal_mesh3_export 1\ncgal_version 5.5\nrefine_s 0.1\nlloyd_s 0.2\nlloyd_rc 4\n\
                    facets_in_complex 0\nvertices 4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\ntets 1\n0 1 2 3\n\
                    boundary 1\n0 2 1\nend\n";
        let m = parse(good).unwrap();
        assert_eq!(m.tets, vec![[0, 1, 2, 3]]);
        assert_eq!(m.lloyd_s, 0.2);
        assert!(parse(&good.replace("0 1 2 3", "0 1 2 4")).is_err());
        assert!(parse(&good.replace("tets 1", "tets 2")).is_err());
        assert!(parse(&good.replace("\nend\n", "\n")).is_err());
        assert!(parse("hello").is_err());
    }

    #[test]
    fn unit_sphere_mesh_is_valid() {
        if skip() {
            return;
        }
        let m = mesh(
            &workspace_root(),
            &CgalShape::Sphere { r: 1.0 },
            &Criteria::new(0.2),
            None,
        )
        .unwrap();
        assert!(m.tets.len() > 1000, "{} tets", m.tets.len());
        let c = check_mesh(&m.vertices, &m.tets, &m.boundary);
        let ball = 4.0 / 3.0 * PI;
        assert!(
            (c.volume / ball - 1.0).abs() < 0.03,
            "volume {} vs {ball}",
            c.volume
        );
        assert_eq!(c.non_positive, 0);
        assert_eq!(c.bad_edges, 0);
        assert_eq!(c.unpaired, 0);
        assert!((c.enclosed - c.volume).abs() < 1e-9, "{c:?}");
        assert_eq!(m.boundary.len(), m.facets_in_complex);
        assert!(m.refine_s > 0.0 && m.lloyd_s > 0.0);
        let q = mesh_quality(&m.vertices, &m.tets, &m.boundary).unwrap();
        assert!(q.vq[0] > 30.0 && q.vq[3] > 0.7 && q.sq[0] > 35.0, "{q:?}");
        let reference = ImplicitSurface::sphere(DVec3::ZERO, 1.0).unwrap();
        let a = surface_accuracy(&m.vertices, &m.boundary, &reference, 2000, 1).unwrap();
        assert!(a.d_mean < 0.02 && a.n_mean < 10.0, "{a:?}");
    }

    #[test]
    fn bad_arguments_fail() {
        if skip() {
            return;
        }
        let bin = ensure_built(&workspace_root()).unwrap();
        let out = bin.with_file_name("bad-args.txt");
        for args in [
            vec!["cube", "1", "--cell-size", "0.2"],
            vec!["sphere", "--cell-size", "0.2"],
            vec!["sphere", "1"],
            vec!["torus", "1", "2", "--cell-size", "0.2"],
            vec!["sphere", "1", "--cell-size", "-1"],
        ] {
            let o = Command::new(&bin)
                .args(&args)
                .arg("--out")
                .arg(&out)
                .output()
                .unwrap();
            assert_eq!(o.status.code(), Some(2), "{args:?}");
            assert!(String::from_utf8_lossy(&o.stderr).contains("error"));
        }
    }

    #[test]
    fn grid_torus_matches_analytic() {
        if skip() {
            return;
        }
        let root = workspace_root();
        let bin = ensure_built(&root).unwrap();
        let path = bin.with_file_name(format!("torus-grid-{}.bin", std::process::id()));
        let torus = implicit_clip::Torus { big_r: 1.0, r: 0.4 };
        let e = DVec3::new(1.6, 1.6, 0.6);
        write_grid(&path, [65, 65, 25], -e, e, |p| torus.value(p)).unwrap();
        let m = mesh(
            &root,
            &CgalShape::Grid(path.clone()),
            &Criteria::new(0.15),
            None,
        );
        let _ = fs::remove_file(&path);
        let m = m.unwrap();
        let c = check_mesh(&m.vertices, &m.tets, &m.boundary);
        let vol = 2.0 * PI * PI * 0.4 * 0.4;
        assert!((c.volume / vol - 1.0).abs() < 0.05, "{} vs {vol}", c.volume);
        assert_eq!((c.bad_edges, c.unpaired, c.non_positive), (0, 0, 0));
    }

    /// 10 Lloyd iterations of the clipped CVT of `shape` from `n` random inside sites; the
    /// sites and their cells' boundary flags.
    fn cvt(shape: &dyn Implicit, n: usize, iterations: usize) -> (Vec<DVec3>, Vec<bool>) {
        let mut sites = sample_inside(shape, n, 1, 100 * n);
        let opts = ClipOptions::default();
        for _ in 0..iterations {
            let c = clip_implicit(shape, &sites, &opts).unwrap();
            for (s, cell) in sites.iter_mut().zip(&c.cells) {
                if cell.volume > 0.0 {
                    *s = cell.centroid;
                }
            }
        }
        let c = clip_implicit(shape, &sites, &opts).unwrap();
        (sites, c.cells.iter().map(|c| c.boundary).collect())
    }

    /// The chapter 5 numbers: CGAL refine + 10 Lloyd on the sphere and torus at ~10k and ~100k
    /// tetrahedra, VQ / SQ means and accuracy, and the CVT dual tetrahedralisation of a sphere
    /// with as many vertices. Run by hand:
    /// `cargo test -p xtask --release cgal_mesh3::tests::ch5_numbers -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn ch5_numbers() {
        if skip() {
            return;
        }
        let root = workspace_root();
        let sizes: Vec<(CgalShape, f64)> = std::env::var("CH5_SIZES")
            .ok()
            .map(|s| {
                s.split(',')
                    .map(|w| {
                        let (k, v) = w.split_once(':').unwrap();
                        let shape = if k == "torus" {
                            CgalShape::Torus { big_r: 1.0, r: 0.4 }
                        } else {
                            CgalShape::Sphere { r: 1.0 }
                        };
                        (shape, v.parse().unwrap())
                    })
                    .collect()
            })
            .unwrap_or_else(|| {
                vec![
                    (CgalShape::Sphere { r: 1.0 }, 0.123),
                    (CgalShape::Sphere { r: 1.0 }, 0.057),
                    (CgalShape::Torus { big_r: 1.0, r: 0.4 }, 0.112),
                    (CgalShape::Torus { big_r: 1.0, r: 0.4 }, 0.052),
                ]
            });
        let mut sphere_vertices = Vec::new();
        for (shape, cs) in &sizes {
            let m = mesh(&root, shape, &Criteria::new(*cs), None).unwrap();
            let c = check_mesh(&m.vertices, &m.tets, &m.boundary);
            let q = mesh_quality(&m.vertices, &m.tets, &m.boundary).unwrap();
            let reference = match shape {
                CgalShape::Torus { big_r, r } => {
                    ImplicitSurface::torus(DVec3::ZERO, *big_r, *r).unwrap()
                }
                _ => ImplicitSurface::sphere(DVec3::ZERO, 1.0).unwrap(),
            };
            let a = surface_accuracy(&m.vertices, &m.boundary, &reference, 5000, 1).unwrap();
            if matches!(shape, CgalShape::Sphere { .. }) {
                sphere_vertices.push(m.vertices.len());
            }
            println!(
                "RESULT cgal {} cell_size={cs} vertices={} tets={} boundary={} refine_s={:.3} \
                 lloyd_s={:.3} volume={:.5} bad_edges={} VQ={:.2}/{:.2}/{:.3}/{:.3} \
                 SQ={:.2}/{:.2}/{:.3}/{:.3} VQ1min={:.2} VQ2max={:.2} Dmean={:.3e} Drmse={:.3e} \
                 Nmean={:.3} Nrmse={:.3}",
                shape.args()[0],
                m.vertices.len(),
                m.tets.len(),
                m.boundary.len(),
                m.refine_s,
                m.lloyd_s,
                c.volume,
                c.bad_edges,
                q.vq[0],
                q.vq[1],
                q.vq[2],
                q.vq[3],
                q.sq[0],
                q.sq[1],
                q.sq[2],
                q.sq[3],
                q.vq1_min,
                q.vq2_max,
                a.d_mean,
                a.d_rmse,
                a.n_mean,
                a.n_rmse
            );
        }
        let sphere = implicit_clip::Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        for n in sphere_vertices {
            let t0 = std::time::Instant::now();
            let (sites, flags) = cvt(&sphere, n, 10);
            let t1 = std::time::Instant::now();
            let d = implicit_clip::dual::dual_tetrahedralisation(&sphere, &sites, &flags).unwrap();
            let t2 = std::time::Instant::now();
            let c = check_mesh(&d.vertices, &d.tets, &d.boundary);
            let q = mesh_quality(&d.vertices, &d.tets, &d.boundary).unwrap();
            let reference = ImplicitSurface::sphere(DVec3::ZERO, 1.0).unwrap();
            let a = surface_accuracy(&d.vertices, &d.boundary, &reference, 5000, 1).unwrap();
            println!(
                "RESULT dual sphere sites={n} tets={} boundary={} cvt10_s={:.3} dual_s={:.3} \
                 volume={:.5} bad_edges={} VQ={:.2}/{:.2}/{:.3}/{:.3} SQ={:.2}/{:.2}/{:.3}/{:.3} \
                 VQ1min={:.2} VQ2max={:.2} Dmean={:.3e} Drmse={:.3e} Nmean={:.3} Nrmse={:.3}",
                d.tets.len(),
                d.boundary.len(),
                (t1 - t0).as_secs_f64(),
                (t2 - t1).as_secs_f64(),
                c.volume,
                c.bad_edges,
                q.vq[0],
                q.vq[1],
                q.vq[2],
                q.vq[3],
                q.sq[0],
                q.sq[1],
                q.sq[2],
                q.sq[3],
                q.vq1_min,
                q.vq2_max,
                a.d_mean,
                a.d_rmse,
                a.n_mean,
                a.n_rmse
            );
        }
    }
}
