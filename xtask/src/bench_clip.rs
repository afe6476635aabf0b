//! `cargo xtask bench clip`: the clipped Voronoi tessellation of `voronoi_clip::clip`, timed
//! in-process on the thesis's Table 6.1 models, against one geogram Lloyd iteration (README
//! reference figure) and against the Rust peer `meshless_voronoi`, run side by side.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glam::DVec3;
use serde::Serialize;
use voronoi_clip::mesh::{self, TriMesh};
use voronoi_clip::{ClipOptions, Clipped};
use xshell::{cmd, Shell};

use crate::harness::{
    self, failure_note, fmt_ratio, human, median, num_after, ratio, target, target_at_least,
    target_below, workspace_root, QuietWait, Result, TargetResult,
};
use crate::{measure, points};

/// Options of `cargo xtask bench clip`.
#[derive(Debug, Clone, clap::Args)]
pub struct ClipArgs {
    /// 1/10 the sites of every row: checks the harness, not the targets.
    #[arg(long)]
    pub quick: bool,
    /// Timed clips per row (medians are reported); the sites are sampled once per row.
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Only this row (repeatable; case-insensitive): ball, homer, bunny, kitten, dragon,
    /// armadillo, ball-100k, cube-100k.
    #[arg(long)]
    pub only: Vec<String>,
    /// Scratch directory: the peer's build, the point file and clip.json.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// Do not wait for an idle machine before each timing.
    #[arg(long)]
    pub no_wait: bool,
}

/// Seed of the sites sampled inside the meshes (`voronoi_clip::mesh::sample_inside`).
const SAMPLE_SEED: u64 = 0x5EED_C119;
/// Seed of the uniform sites in the unit cube (`points::uniform`).
const CUBE_SEED: u64 = 0x5EED_C11B;
/// Kill the peer after this long.
const PEER_TIMEOUT: Duration = Duration::from_secs(900);
/// The conservation bound: |sum of cell volumes - mesh volume| / mesh volume.
const CONSERVATION: f64 = 1e-9;
/// The speed-up over the thesis's C++/CGAL clipping that is asked for.
const SPEEDUP: f64 = 100.0;

/// What a row is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
enum Peer {
    /// Thesis Table 6.1 (C++/CGAL, one 3.3 GHz Xeon core): ours must be 100x faster.
    Thesis,
    /// One Lloyd iteration of geogram's volumetric CVT (README figure; geogram is not run here).
    GeogramLloyd,
    /// `meshless_voronoi` on the same points in the unit cube, run side by side.
    MeshlessVoronoi,
}

/// Where a row's volume comes from.
#[derive(Debug, Clone, Copy)]
enum Domain {
    /// A file of `../shared/models/`.
    Model(&'static str),
    /// A file of `../shared/anchors/`.
    Anchor(&'static str),
    /// The unit cube as 12 triangles.
    UnitCube,
}

#[derive(Debug, Clone)]
struct RowSpec {
    /// The `--only` key.
    key: &'static str,
    name: String,
    domain: Domain,
    sites: usize,
    peer: Peer,
    /// The reference seconds (thesis or README); `None`: measured here.
    reference_s: Option<f64>,
}

/// The thesis rows: key, name, our mesh, sites, thesis seconds (Table 6.1).
const THESIS: [(&str, &str, &str, usize, f64); 6] = [
    ("ball", "Ball", "ball.obj", 1000, 0.55),
    ("homer", "Homer", "homer.obj", 35_000, 28.66),
    (
        "bunny",
        "Bunny",
        "stanford-bunny-watertight.obj",
        50_000,
        30.06,
    ),
    ("kitten", "Kitten", "kitten.obj", 80_000, 54.57),
    ("dragon", "Dragon", "dragon.obj", 100_000, 99.09),
    (
        "armadillo",
        "Armadillo",
        "armadillo-173k-loop.obj",
        100_000,
        103.06,
    ),
];

/// The surface geogram's Lloyd figure was measured in (the unit icosphere, 5120 triangles).
const GEOGRAM_BALL: &str = "ball-icosphere4.obj";

fn specs(quick: bool) -> Vec<RowSpec> {
    let scale = |n: usize| if quick { n / 10 } else { n };
    let mut v: Vec<RowSpec> = THESIS
        .iter()
        .map(|&(key, name, file, n, s)| RowSpec {
            key,
            name: name.to_string(),
            domain: Domain::Model(file),
            sites: scale(n),
            peer: Peer::Thesis,
            reference_s: Some(s),
        })
        .collect();
    let big = scale(100_000);
    v.push(RowSpec {
        key: "ball-100k",
        name: format!("Ball-{}", human(big)),
        domain: Domain::Anchor(GEOGRAM_BALL),
        sites: big,
        peer: Peer::GeogramLloyd,
        // README: one Lloyd iteration 0.245 s at 10k seeds, 1.38 s at 100k seeds
        reference_s: Some(if quick { 0.245 } else { 1.38 }),
    });
    v.push(RowSpec {
        key: "cube-100k",
        name: format!("Cube-{}", human(big)),
        domain: Domain::UnitCube,
        sites: big,
        peer: Peer::MeshlessVoronoi,
        reference_s: None,
    });
    v
}

/// The rows `--only` selects (all for none); an error names the keys when one matches nothing.
fn select(all: Vec<RowSpec>, only: &[String]) -> Result<Vec<RowSpec>> {
    if only.is_empty() {
        return Ok(all);
    }
    let hit =
        |s: &RowSpec, o: &str| s.key.eq_ignore_ascii_case(o) || s.name.eq_ignore_ascii_case(o);
    if let Some(bad) = only.iter().find(|o| !all.iter().any(|s| hit(s, o))) {
        let keys: Vec<&str> = all.iter().map(|s| s.key).collect();
        return Err(format!("--only {bad}: no such row (rows: {})", keys.join(", ")).into());
    }
    Ok(all
        .into_iter()
        .filter(|s| only.iter().any(|o| hit(s, o)))
        .collect())
}

/// What the meshless_voronoi program printed.
#[derive(Debug, Default, Clone, PartialEq, Serialize)]
pub struct MeshlessOut {
    /// `N=`
    pub n: Option<usize>,
    /// `median=` seconds.
    pub median_s: Option<f64>,
    /// `volume=`: the sum of its cell volumes.
    pub volume: Option<f64>,
}

/// Parses the `RESULT meshless_voronoi N=... median=... volume=...` line.
pub fn parse_meshless(stdout: &str) -> MeshlessOut {
    stdout
        .lines()
        .filter_map(|l| l.trim().strip_prefix("RESULT meshless_voronoi "))
        .next_back()
        .map(|r| MeshlessOut {
            n: num_after(r, "N="),
            median_s: num_after(r, "median="),
            volume: num_after(r, "volume="),
        })
        .unwrap_or_default()
}

/// Sum with Neumaier's compensation: the conservation check must measure the clip, not the
/// rounding of a 10^5-term sum.
fn compensated_sum(v: impl IntoIterator<Item = f64>) -> f64 {
    // regularity owns the compensated sum; the bench only folds into it
    v.into_iter()
        .collect::<regularity::CompensatedSum>()
        .value()
}

/// One row's result (`None` fields are n/a).
#[derive(Debug, Clone, Serialize)]
struct RowResult {
    key: String,
    name: String,
    peer: Peer,
    /// The mesh file, or `unit cube`.
    domain: String,
    triangles: Option<usize>,
    sites: usize,
    /// The point file given to the peer.
    xyz: Option<String>,
    boundary_cells: Option<usize>,
    pieces: Option<usize>,
    crossings: Option<usize>,
    exact_tests: Option<usize>,
    duplicate_sites: Option<usize>,
    /// What validating the mesh found (and fixed).
    mesh_warnings: Vec<String>,
    /// Loading and validating the mesh, seconds (not timed as clipping).
    load_s: Option<f64>,
    /// Sampling the sites, seconds (not timed as clipping).
    sample_s: Option<f64>,
    /// Median seconds of `voronoi_clip::clip`.
    ours_median_s: Option<f64>,
    ours_runs_s: Vec<f64>,
    mesh_volume: Option<f64>,
    volume_sum: Option<f64>,
    /// |volume_sum - mesh_volume| / mesh_volume.
    rel_volume_error: Option<f64>,
    /// What the reference seconds are.
    reference: String,
    /// Reference seconds: thesis, README, or the peer's median measured here.
    reference_s: Option<f64>,
    /// The reference was run here, side by side.
    reference_measured: bool,
    /// The peer's sum of cell volumes.
    peer_volume: Option<f64>,
    peer_process_wall_s: Option<f64>,
    peer_maxrss_bytes: Option<u64>,
    /// reference_s / ours_median_s.
    speedup: Option<f64>,
    /// ours_median_s / reference_s.
    ratio_ours_over_reference: Option<f64>,
    /// Why the row (or its comparison) is n/a.
    notes: Vec<String>,
    checks: Vec<String>,
}

impl RowResult {
    fn new(spec: &RowSpec, domain: String) -> Self {
        Self {
            key: spec.key.to_string(),
            name: spec.name.clone(),
            peer: spec.peer,
            domain,
            triangles: None,
            sites: spec.sites,
            xyz: None,
            boundary_cells: None,
            pieces: None,
            crossings: None,
            exact_tests: None,
            duplicate_sites: None,
            mesh_warnings: Vec::new(),
            load_s: None,
            sample_s: None,
            ours_median_s: None,
            ours_runs_s: Vec::new(),
            mesh_volume: None,
            volume_sum: None,
            rel_volume_error: None,
            reference: String::new(),
            reference_s: spec.reference_s,
            reference_measured: false,
            peer_volume: None,
            peer_process_wall_s: None,
            peer_maxrss_bytes: None,
            speedup: None,
            ratio_ours_over_reference: None,
            notes: Vec::new(),
            checks: Vec::new(),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
struct Report {
    quick: bool,
    runs: usize,
    /// Threads of our clip and of the peer (all cores).
    threads: usize,
    cores: usize,
    sample_seed: u64,
    cube_seed: u64,
    meshless_built: bool,
    notes: Vec<String>,
    rows: Vec<RowResult>,
    targets: Vec<TargetResult>,
}

struct Ctx<'a> {
    root: &'a Path,
    out: &'a Path,
    runs: usize,
    quiet: QuietWait,
    meshless: Option<PathBuf>,
}

/// Copies the peer's cargo project from `../shared/anchors/meshless-voronoi` into
/// `OUT/clip/meshless-voronoi` (cargo writes a Cargo.lock next to the manifest, and the shared
/// folder is not ours to write) and builds it into `OUT/meshless-target`.
fn build_meshless(sh: &Shell, root: &Path, out: &Path, notes: &mut Vec<String>) -> Option<PathBuf> {
    let src = root.join("../shared/anchors/meshless-voronoi");
    let copy = out.join("clip").join("meshless-voronoi");
    let target_dir = out.join("meshless-target");
    let bin = target_dir.join("release").join("meshless-voronoi-bench");
    let mut fail = |msg: String| {
        let msg = format!("{msg}: the meshless_voronoi comparison is skipped (n/a)");
        eprintln!("warning: {msg}");
        notes.push(msg);
        None
    };
    if !src.join("Cargo.toml").exists() {
        return fail(format!(
            "meshless_voronoi peer source {} not found (../shared absent?)",
            src.display()
        ));
    }
    // Copy only what changed, so cargo's fingerprints keep the last build.
    let copied = (|| -> std::io::Result<()> {
        std::fs::create_dir_all(copy.join("src"))?;
        let mut files = vec![PathBuf::from("Cargo.toml")];
        for e in std::fs::read_dir(src.join("src"))? {
            let e = e?;
            if e.file_type()?.is_file() {
                files.push(Path::new("src").join(e.file_name()));
            }
        }
        for rel in files {
            let bytes = std::fs::read(src.join(&rel))?;
            if std::fs::read(copy.join(&rel)).ok().as_deref() != Some(&bytes[..]) {
                std::fs::write(copy.join(&rel), &bytes)?;
            }
        }
        Ok(())
    })();
    if let Err(e) = copied {
        return fail(format!(
            "could not copy the meshless_voronoi peer to {}: {e}",
            copy.display()
        ));
    }
    let cargo = harness::cargo();
    let manifest = copy.join("Cargo.toml");
    eprintln!("building the meshless_voronoi peer (release; the first build downloads it) ...");
    if let Err(e) = cmd!(
        sh,
        "{cargo} build --release --manifest-path {manifest} --target-dir {target_dir}"
    )
    .run()
    {
        return fail(format!(
            "the meshless_voronoi peer could not be built ({e}; no network for crates.io?)"
        ));
    }
    if bin.exists() {
        Some(bin)
    } else {
        fail(format!("{} missing after the build", bin.display()))
    }
}

/// The row's mesh, loaded and validated: (mesh, validation warnings, seconds taken).
fn load_domain(
    root: &Path,
    domain: Domain,
) -> std::result::Result<(TriMesh, Vec<String>, f64), String> {
    let t = Instant::now();
    let path = match domain {
        Domain::UnitCube => return Ok((TriMesh::cube(DVec3::ZERO, DVec3::ONE), Vec::new(), 0.0)),
        Domain::Model(f) => root.join("../shared/models").join(f),
        Domain::Anchor(f) => root.join("../shared/anchors").join(f),
    };
    let (m, report) = match mesh::load_validated(&path) {
        // dragon.obj folds through itself in a few places: timed as it is, and said so
        Err(e @ mesh::MeshError::SelfIntersection { .. }) => {
            let checks = mesh::Checks {
                self_intersections: false,
            };
            let (m, mut r) = mesh::load_validated_with(&path, checks).map_err(|e| e.to_string())?;
            r.warnings.push(format!(
                "{e}: clipped as it is (refused by vcvt --mesh; cells of the signed volume)"
            ));
            (m, r)
        }
        other => other.map_err(|e| e.to_string())?,
    };
    for w in &report.warnings {
        eprintln!("  mesh: {w}");
    }
    Ok((m, report.warnings, t.elapsed().as_secs_f64()))
}

fn domain_label(domain: Domain) -> String {
    match domain {
        Domain::UnitCube => "unit cube (12 triangles)".to_string(),
        Domain::Model(f) => format!("models/{f}"),
        Domain::Anchor(f) => format!("anchors/{f}"),
    }
}

/// Clips `runs` times; the first result and the seconds of every run.
fn time_clip(
    mesh: &TriMesh,
    sites: &[DVec3],
    runs: usize,
) -> std::result::Result<(Clipped, Vec<f64>, Vec<f64>), String> {
    let opts = ClipOptions {
        threads: 0,
        meshes: false,
        winding: false,
    };
    let mut first = None;
    let mut secs = Vec::with_capacity(runs);
    let mut sums = Vec::with_capacity(runs);
    for r in 0..runs {
        let t = Instant::now();
        let c = voronoi_clip::clip(mesh, sites, &opts).map_err(|e| format!("clip failed: {e}"))?;
        let dt = t.elapsed().as_secs_f64();
        eprintln!("  clip run {}/{runs}: {dt:.4} s", r + 1);
        secs.push(dt);
        sums.push(compensated_sum(c.cells.iter().map(|c| c.volume)));
        if first.is_none() {
            first = Some(c);
        }
    }
    let first = first.ok_or("no run")?;
    Ok((first, secs, sums))
}

fn run_row(ctx: &Ctx<'_>, spec: &RowSpec) -> RowResult {
    let mut r = RowResult::new(spec, domain_label(spec.domain));
    r.reference = match spec.peer {
        Peer::Thesis => "thesis Table 6.1 (C++/CGAL, one 3.3 GHz Xeon core)".to_string(),
        Peer::GeogramLloyd => format!(
            "geogram: one Lloyd iteration of its volumetric CVT at {} seeds, 2 threads \
             (../shared/anchors/README.md reference figure; geogram is not run here)",
            human(spec.sites)
        ),
        Peer::MeshlessVoronoi => {
            "meshless_voronoi 0.7 (Voronoi::build clipped to the box), run side by side".into()
        }
    };
    eprintln!("\n== {} ({}, {} sites)", spec.name, r.domain, spec.sites);
    let (mesh, warnings, load_s) = match load_domain(ctx.root, spec.domain) {
        Ok(m) => m,
        Err(e) => {
            r.notes.push(format!("mesh not loaded: {e}"));
            return r;
        }
    };
    r.load_s = Some(load_s);
    r.mesh_warnings = warnings;
    r.triangles = Some(mesh.triangles.len());
    let mesh_volume = mesh.volume();
    r.mesh_volume = Some(mesh_volume);

    let t = Instant::now();
    let sites: Vec<DVec3> = if let Domain::UnitCube = spec.domain {
        let pts = points::uniform(spec.sites, CUBE_SEED);
        let xyz = ctx
            .out
            .join("clip")
            .join(format!("uniform-{}.xyz", human(spec.sites)));
        if let Err(e) = std::fs::create_dir_all(ctx.out.join("clip"))
            .and_then(|()| points::write_xyz(&xyz, &pts))
        {
            r.notes
                .push(format!("could not write {}: {e}", xyz.display()));
        } else {
            r.xyz = Some(xyz.display().to_string());
        }
        pts.iter().map(|&p| DVec3::from_array(p)).collect()
    } else {
        mesh::sample_inside(&mesh, spec.sites, SAMPLE_SEED)
    };
    r.sample_s = Some(t.elapsed().as_secs_f64());
    if sites.len() != spec.sites {
        r.notes.push(format!(
            "sampling gave {} of {} sites (does the mesh enclose a volume?)",
            sites.len(),
            spec.sites
        ));
        return r;
    }

    ctx.quiet.wait(&format!("ours on {}", spec.name));
    match time_clip(&mesh, &sites, ctx.runs) {
        Ok((c, secs, sums)) => {
            r.boundary_cells = Some(c.stats.boundary_cells);
            r.pieces = Some(c.stats.pieces);
            r.crossings = Some(c.stats.crossings);
            r.exact_tests = Some(c.stats.exact_tests);
            r.duplicate_sites = Some(c.stats.duplicate_sites);
            if c.cells.len() != sites.len() {
                r.checks
                    .push(format!("{} cells for {} sites", c.cells.len(), sites.len()));
            }
            if sums.iter().any(|s| s.to_bits() != sums[0].to_bits()) {
                r.checks.push(format!(
                    "the sum of cell volumes differs between runs: {sums:?} (the clip should be \
                     deterministic)"
                ));
            }
            r.volume_sum = Some(sums[0]);
            r.rel_volume_error = Some((sums[0] - mesh_volume).abs() / mesh_volume);
            r.ours_median_s = median(&secs);
            r.ours_runs_s = secs;
        }
        Err(e) => {
            r.notes.push(e);
            return r;
        }
    }
    drop(sites);

    if spec.peer == Peer::MeshlessVoronoi {
        match (&ctx.meshless, r.xyz.clone()) {
            (None, _) => r
                .notes
                .push("meshless_voronoi peer not built: comparison skipped".to_string()),
            (Some(_), None) => r
                .notes
                .push("no point file for the peer: comparison skipped".to_string()),
            (Some(bin), Some(xyz)) => run_meshless(ctx, bin, &xyz, &mut r),
        }
    }
    r.speedup = ratio(r.reference_s, r.ours_median_s);
    r.ratio_ours_over_reference = ratio(r.ours_median_s, r.reference_s);
    r.checks.extend(ctx.quiet.take_busy());
    r
}

fn run_meshless(ctx: &Ctx<'_>, bin: &Path, xyz: &str, r: &mut RowResult) {
    let mut args = vec![xyz.to_string(), ctx.runs.to_string()];
    args.extend(["0", "0", "0", "1", "1", "1"].map(String::from));
    ctx.quiet.wait(&format!("meshless_voronoi on {}", r.name));
    eprintln!("  $ {} {}", bin.display(), args.join(" "));
    match measure::run(bin, &args, ctx.root, PEER_TIMEOUT, true) {
        Err(e) => r
            .notes
            .push(format!("could not start {}: {e}", bin.display())),
        Ok(m) if !m.success() => r.notes.push(failure_note(&m, "meshless_voronoi")),
        Ok(m) => {
            let o = parse_meshless(&m.stdout);
            r.peer_process_wall_s = Some(m.wall_s);
            r.peer_maxrss_bytes = Some(m.maxrss_bytes);
            r.peer_volume = o.volume;
            match o.median_s {
                Some(s) => {
                    r.reference_s = Some(s);
                    r.reference_measured = true;
                }
                None => r
                    .notes
                    .push("meshless_voronoi: no RESULT line on stdout".to_string()),
            }
            if o.n != Some(r.sites) {
                r.checks.push(format!(
                    "meshless_voronoi read N={:?}, expected {}",
                    o.n, r.sites
                ));
            }
            if let (Some(v), Some(mv)) = (o.volume, r.mesh_volume) {
                let e = (v - mv).abs() / mv;
                if e >= CONSERVATION {
                    r.checks.push(format!(
                        "meshless_voronoi's volumes sum to {v} (relative error {e:.2e})"
                    ));
                }
            }
        }
    }
}

/// Seconds for the clip table: four decimals below 10 s.
fn fmt_secs(v: Option<f64>) -> String {
    match v {
        Some(x) if x < 10.0 => format!("{x:.4}"),
        Some(x) => format!("{x:.2}"),
        None => "n/a".to_string(),
    }
}

fn fmt_opt<T: ToString>(v: Option<T>) -> String {
    v.map_or_else(|| "n/a".to_string(), |x| x.to_string())
}

fn fmt_err(v: Option<f64>) -> String {
    v.map_or_else(|| "n/a".to_string(), |x| format!("{x:.2e}"))
}

/// Runs the benchmark; prints the tables and writes `OUT/clip.json`.
pub fn clip(args: &ClipArgs) -> Result<()> {
    if args.runs == 0 {
        return Err("--runs must be at least 1".into());
    }
    let root = workspace_root();
    let rows = select(specs(args.quick), &args.only)?;
    if cfg!(debug_assertions) {
        return harness::rerun_in_release(&root);
    }
    let out = harness::under_root(&root, &args.out);
    std::fs::create_dir_all(out.join("clip"))?;
    let sh = Shell::new()?;
    sh.change_dir(&root);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut notes = Vec::new();
    let meshless = if rows.iter().any(|r| r.peer == Peer::MeshlessVoronoi) {
        build_meshless(&sh, &root, &out, &mut notes)
    } else {
        None
    };
    let ctx = Ctx {
        root: &root,
        out: &out,
        runs: args.runs,
        quiet: QuietWait::new(&root, !args.no_wait),
        meshless,
    };
    let results: Vec<RowResult> = rows.iter().map(|s| run_row(&ctx, s)).collect();
    let (targets, status) = clip_targets(&results, args.quick, cores);
    let report = Report {
        quick: args.quick,
        runs: args.runs,
        threads: cores,
        cores,
        sample_seed: SAMPLE_SEED,
        cube_seed: CUBE_SEED,
        meshless_built: ctx.meshless.is_some(),
        notes,
        rows: results,
        targets,
    };
    print!("{}", clip_text(&report, &status));
    let json_path = out.join("clip.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&report)? + "\n")?;
    println!("wrote {}", json_path.display());
    Ok(())
}

/// Each row's speed and conservation verdicts, for the tables.
struct RowStatus {
    speed: &'static str,
    conservation: &'static str,
}

/// The speed target of each row (against its peer) and its conservation target.
fn clip_targets(
    results: &[RowResult],
    quick: bool,
    cores: usize,
) -> (Vec<TargetResult>, Vec<RowStatus>) {
    let tag = if quick {
        " [--quick sizes: indicative only]"
    } else {
        ""
    };
    let mut targets = Vec::new();
    let mut status = Vec::new();
    for r in results {
        let t = match r.peer {
            Peer::Thesis => target_at_least(
                format!(
                    "{}: speed-up over the thesis ({} s / ours) >= {SPEEDUP}{tag}",
                    r.name,
                    fmt_opt(r.reference_s)
                ),
                r.speedup,
                SPEEDUP,
            ),
            Peer::GeogramLloyd => target_below(
                format!(
                    "{}: one clip < one geogram Lloyd iteration at {} seeds ({} s: README \
                     reference figure, geogram not run here){tag}",
                    r.name,
                    human(r.sites),
                    fmt_opt(r.reference_s)
                ),
                r.ours_median_s,
                r.reference_s.unwrap_or(f64::NAN),
            ),
            Peer::MeshlessVoronoi => target(
                format!(
                    "{}: ours / meshless_voronoi <= 1.0 (both on {cores} cores, side by side){tag}",
                    r.name
                ),
                r.ratio_ours_over_reference,
                1.0,
            ),
        };
        let c = target_below(
            format!(
                "{}: conservation |sum of cell volumes - mesh volume| / mesh volume < 1e-9",
                r.name
            ),
            r.rel_volume_error,
            CONSERVATION,
        );
        status.push(RowStatus {
            speed: t.status,
            conservation: c.status,
        });
        targets.push(t);
        targets.push(c);
    }
    (targets, status)
}

/// The printed report: the header, the thesis and peer tables, each row's details, the
/// targets and the notes.
fn clip_text(report: &Report, status: &[RowStatus]) -> String {
    let (results, cores) = (&report.rows, report.cores);
    let mut s = String::new();
    let _ =
        writeln!(
        s,
        "\nClipped Voronoi tessellation, voronoi_clip::clip in-process (release, meshes: false), \
         median of {} run(s) of the clip alone (Delaunay + clipping; mesh loading and site \
         sampling not timed, sites sampled once, seed {SAMPLE_SEED:#x}); ours on all {cores} \
         cores{}",
        report.runs,
        if report.quick { "; --quick: 1/10 the sites" } else { "" }
    );
    let _ = writeln!(
        s,
        "thesis = Table 6.1, C++/CGAL on one 3.3 GHz Xeon core; target: {SPEEDUP}x faster; \
         vol. error = |sum of cell volumes - mesh volume| / mesh volume"
    );
    thesis_table(&mut s, results, status);
    peer_table(&mut s, results, status);
    let _ = writeln!(s);
    for r in results {
        row_lines(&mut s, r);
    }
    s.push_str(&harness::format_targets(&report.targets));
    for n in &report.notes {
        let _ = writeln!(s, "note: {n}");
    }
    if results.iter().any(|r| r.peer == Peer::GeogramLloyd) {
        let _ = writeln!(
            s,
            "note: the geogram figure is the reference figure of ../shared/anchors/README.md \
             (measured on this machine class, 2 threads, in a 9,295-tet mesh of {GEOGRAM_BALL}); \
             geogram cannot be run here, so that row is not a side-by-side comparison"
        );
    }
    s
}

/// The rows against the thesis's Table 6.1.
fn thesis_table(s: &mut String, results: &[RowResult], status: &[RowStatus]) {
    let thesis_rows: Vec<Vec<String>> = results
        .iter()
        .zip(status)
        .filter(|(r, _)| r.peer == Peer::Thesis)
        .map(|(r, st)| {
            vec![
                r.name.clone(),
                r.domain.clone(),
                fmt_opt(r.triangles),
                r.sites.to_string(),
                fmt_opt(r.boundary_cells),
                fmt_secs(r.ours_median_s),
                fmt_opt(r.reference_s),
                r.speedup
                    .map_or_else(|| "n/a".to_string(), |x| format!("{x:.1}x")),
                st.speed.to_string(),
                fmt_err(r.rel_volume_error),
                st.conservation.to_string(),
            ]
        })
        .collect();
    if !thesis_rows.is_empty() {
        let header = [
            "row",
            "our mesh",
            "triangles",
            "sites",
            "boundary cells",
            "ours s",
            "thesis s",
            "speed-up",
            ">= 100x",
            "vol. error",
            "< 1e-9",
        ]
        .map(String::from);
        s.push_str(&harness::markdown_table(&header, &thesis_rows));
    }
}

/// The rows against a peer program (geogram's figure, meshless_voronoi run here).
fn peer_table(s: &mut String, results: &[RowResult], status: &[RowStatus]) {
    let peer_rows: Vec<Vec<String>> = results
        .iter()
        .zip(status)
        .filter(|(r, _)| r.peer != Peer::Thesis)
        .map(|(r, st)| {
            let (peer, bound) = match r.peer {
                Peer::GeogramLloyd => ("geogram Lloyd it. (README figure, not run)", "ours < peer"),
                _ => ("meshless_voronoi (run here)", "ours/peer <= 1.0"),
            };
            vec![
                r.name.clone(),
                r.domain.clone(),
                fmt_opt(r.triangles),
                r.sites.to_string(),
                fmt_opt(r.boundary_cells),
                fmt_secs(r.ours_median_s),
                peer.to_string(),
                fmt_secs(r.reference_s),
                fmt_ratio(r.ratio_ours_over_reference),
                bound.to_string(),
                st.speed.to_string(),
                fmt_err(r.rel_volume_error),
                st.conservation.to_string(),
            ]
        })
        .collect();
    if !peer_rows.is_empty() {
        let header = [
            "row",
            "domain",
            "triangles",
            "sites",
            "boundary cells",
            "ours s",
            "peer",
            "peer s",
            "ours/peer",
            "target",
            "status",
            "vol. error",
            "< 1e-9",
        ]
        .map(String::from);
        let _ = writeln!(s);
        s.push_str(&harness::markdown_table(&header, &peer_rows));
    }
}

/// One row's runs, counters, volumes, peer details, warnings, notes and checks.
fn row_lines(s: &mut String, r: &RowResult) {
    let runs: Vec<String> = r.ours_runs_s.iter().map(|x| format!("{x:.4}")).collect();
    let _ = writeln!(
        s,
        "{}: runs [{}] s; pieces {}, crossings {}, exact tests {}, duplicate sites {}; mesh \
         volume {}, sum of cell volumes {}; load+validate {} s, sampling {} s (not timed)",
        r.name,
        runs.join(", "),
        fmt_opt(r.pieces),
        fmt_opt(r.crossings),
        fmt_opt(r.exact_tests),
        fmt_opt(r.duplicate_sites),
        r.mesh_volume
            .map_or("n/a".to_string(), |v| format!("{v:.12e}")),
        r.volume_sum
            .map_or("n/a".to_string(), |v| format!("{v:.12e}")),
        fmt_secs(r.load_s),
        fmt_secs(r.sample_s),
    );
    if r.reference_measured {
        let _ = writeln!(
            s,
            "  meshless_voronoi: median {} s, volumes sum to {}, process wall {} s, peak RSS \
             {}; ratio ours/meshless_voronoi = {}",
            fmt_secs(r.reference_s),
            r.peer_volume
                .map_or("n/a".to_string(), |v| format!("{v:.12e}")),
            fmt_secs(r.peer_process_wall_s),
            r.peer_maxrss_bytes.map_or("n/a".to_string(), |b| format!(
                "{:.1} MiB",
                b as f64 / (1u64 << 20) as f64
            )),
            fmt_ratio(r.ratio_ours_over_reference),
        );
    }
    for w in &r.mesh_warnings {
        let _ = writeln!(s, "  mesh: {w}");
    }
    for n in &r.notes {
        let _ = writeln!(s, "  n/a: {n}");
    }
    for c in &r.checks {
        let _ = writeln!(s, "  CHECK: {c}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_and_selection() {
        let full = specs(false);
        let keys: Vec<&str> = full.iter().map(|s| s.key).collect();
        assert_eq!(
            keys,
            [
                "ball",
                "homer",
                "bunny",
                "kitten",
                "dragon",
                "armadillo",
                "ball-100k",
                "cube-100k"
            ]
        );
        let sites: Vec<usize> = full.iter().map(|s| s.sites).collect();
        assert_eq!(
            sites,
            [1000, 35_000, 50_000, 80_000, 100_000, 100_000, 100_000, 100_000]
        );
        let quick = specs(true);
        assert_eq!(quick[0].sites, 100);
        assert_eq!(quick[6].name, "Ball-10k");
        assert_eq!(quick[6].reference_s, Some(0.245));
        assert_eq!(quick[6].key, "ball-100k");

        let one = select(specs(false), &["BALL".to_string()]).unwrap();
        assert_eq!(one.len(), 1);
        assert_eq!(one[0].key, "ball");
        let two = select(
            specs(false),
            &["cube-100k".to_string(), "Dragon".to_string()],
        )
        .unwrap();
        assert_eq!(
            two.iter().map(|s| s.key).collect::<Vec<_>>(),
            ["dragon", "cube-100k"]
        );
        let e = select(specs(false), &["teapot".to_string()]).unwrap_err();
        assert!(e.to_string().contains("--only teapot: no such row"), "{e}");
        assert_eq!(select(specs(true), &[]).unwrap().len(), 8);
    }

    #[test]
    fn parses_the_meshless_program() {
        let o = parse_meshless(
            "noise\nRESULT meshless_voronoi N=100000 median=1.4100 volume=1.000000000000\n",
        );
        assert_eq!(o.n, Some(100_000));
        assert_eq!(o.median_s, Some(1.41));
        assert_eq!(o.volume, Some(1.0));
        assert_eq!(parse_meshless("nothing\n"), MeshlessOut::default());
    }

    #[test]
    fn compensated_sum_is_exact_where_naive_is_not() {
        let v = [1.0, 1e100, 1.0, -1e100];
        assert_eq!(compensated_sum(v), 2.0);
        let tenth = compensated_sum(std::iter::repeat_n(0.1, 10));
        assert_eq!(tenth, 1.0);
    }

    #[test]
    fn clips_the_cube_and_conserves_volume() {
        let cube = TriMesh::cube(DVec3::ZERO, DVec3::ONE);
        let sites: Vec<DVec3> = points::uniform(200, 3)
            .into_iter()
            .map(DVec3::from_array)
            .collect();
        let (c, secs, sums) = time_clip(&cube, &sites, 2).unwrap();
        assert_eq!(c.cells.len(), 200);
        assert_eq!(secs.len(), 2);
        assert_eq!(sums[0].to_bits(), sums[1].to_bits());
        assert!((sums[0] - 1.0).abs() < 1e-12, "{}", sums[0]);
    }

    #[test]
    fn missing_mesh_is_an_error_not_a_panic() {
        let e = load_domain(Path::new("/nonexistent"), Domain::Model("nope.obj")).unwrap_err();
        assert!(e.contains("nope.obj"), "{e}");
    }
}
