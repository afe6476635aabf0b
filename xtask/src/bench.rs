//! `cargo xtask bench delaunay`: our 3D Delaunay against CGAL's, side by side, same inputs.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use xshell::{cmd, Shell};

use crate::harness::{
    self, dpkg_has, failure_note, fmt_ratio, fmt_s, human, median, newer, num_after, ratio, target,
    workspace_root, QuietWait, Result, TargetResult,
};
use crate::measure::{self, Measured};
use crate::points;

/// Options of `cargo xtask bench delaunay`.
#[derive(Debug, Clone, clap::Args)]
pub struct DelaunayArgs {
    /// Reduced sizes (10^5 uniform, the other sets 1/8 the size): checks the harness, not the targets.
    #[arg(long)]
    pub quick: bool,
    /// Timed runs per configuration (medians are reported).
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Scratch directory for the peer binaries, the point files and delaunay.json.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// Threads of the parallel runs (ours and CGAL's); default: all cores.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Only the point sets whose name contains this (repeatable).
    #[arg(long)]
    pub only: Vec<String>,
    /// Kill a single benchmark process after this many seconds.
    #[arg(long, default_value_t = 900)]
    pub timeout_s: u64,
    /// Benchmark this executable as "ours" instead of building target/release/vcvt (it gets the
    /// same arguments: `delaunay FILE.xyz --threads T`).
    #[arg(long)]
    pub ours_bin: Option<PathBuf>,
    /// Do not wait for an idle machine before each timed program.
    #[arg(long)]
    pub no_wait: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
enum Role {
    /// 10^6 uniform (10^5 with --quick): the speed and memory targets.
    Large,
    /// 250k uniform: the reference for the degenerate sets.
    Uniform250k,
    Bcc,
    Grid,
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Uniform { n: usize, seed: u64 },
    Bcc { m: usize, seed: u64 },
    Grid { m: usize, seed: u64 },
}

#[derive(Debug, Clone)]
struct SetSpec {
    name: String,
    stem: String,
    role: Role,
    kind: Kind,
}

fn specs(quick: bool) -> Vec<SetSpec> {
    let (big, small, bcc_m, grid_m) = if quick {
        (100_000, 31_250, 25, 32)
    } else {
        (1_000_000, 250_000, 50, 63)
    };
    vec![
        SetSpec {
            name: format!("uniform-{}", human(big)),
            stem: format!("uniform-{big}"),
            role: Role::Large,
            kind: Kind::Uniform {
                n: big,
                seed: 0x5EED_0001,
            },
        },
        SetSpec {
            name: format!("uniform-{}", human(small)),
            stem: format!("uniform-{small}"),
            role: Role::Uniform250k,
            kind: Kind::Uniform {
                n: small,
                seed: 0x5EED_0002,
            },
        },
        SetSpec {
            name: format!("bcc-2x{bcc_m}^3"),
            stem: format!("bcc-2x{bcc_m}"),
            role: Role::Bcc,
            kind: Kind::Bcc {
                m: bcc_m,
                seed: 0x5EED_0003,
            },
        },
        SetSpec {
            name: format!("grid-{grid_m}^3"),
            stem: format!("grid-{grid_m}"),
            role: Role::Grid,
            kind: Kind::Grid {
                m: grid_m,
                seed: 0x5EED_0004,
            },
        },
    ]
}

fn generate(kind: Kind) -> Vec<[f64; 3]> {
    match kind {
        Kind::Uniform { n, seed } => points::uniform(n, seed),
        Kind::Bcc { m, seed } => points::bcc(m, seed),
        Kind::Grid { m, seed } => points::grid(m, seed),
    }
}

/// What the CGAL program printed.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct CgalOut {
    /// `CGAL 5.5.1, N=...`
    pub version: Option<String>,
    /// `RESULT cgal_seq N=... median=...`
    pub seq_median: Option<f64>,
    /// `RESULT cgal_parT N=... median=...`: (T, median)
    pub par_median: Option<(usize, f64)>,
    /// `finite cells` of the first run line.
    pub finite_cells: Option<u64>,
    /// `vertices` of the first run line.
    pub vertices: Option<u64>,
    /// `valid=0` seen on a run line (CGAL's own is_valid failed).
    pub invalid: bool,
}

/// Parses the stdout of `cgal_delaunay3`.
pub fn parse_cgal(stdout: &str) -> CgalOut {
    let mut o = CgalOut::default();
    for line in stdout.lines() {
        let t = line.trim();
        if let Some(v) = t.strip_prefix("CGAL ") {
            o.version = v.split(',').next().map(str::to_string);
        } else if let Some(r) = t.strip_prefix("RESULT cgal_seq ") {
            o.seq_median = num_after(r, "median=");
        } else if let Some(r) = t.strip_prefix("RESULT cgal_par") {
            let threads = r.split_whitespace().next().and_then(|s| s.parse().ok());
            if let (Some(th), Some(m)) = (threads, num_after(r, "median=")) {
                o.par_median = Some((th, m));
            }
        } else if t.contains(" run ") && t.contains("finite cells") {
            if o.finite_cells.is_none() {
                o.finite_cells = num_after(t, "finite cells ");
                o.vertices = num_after(t, "(vertices ");
            }
            if t.contains("valid=0") {
                o.invalid = true;
            }
        }
    }
    o
}

/// The one JSON line `vcvt delaunay` prints.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct OursLine {
    /// Points read from the file.
    pub points: Option<u64>,
    /// Distinct points inserted.
    pub distinct: Option<u64>,
    /// Finite tetrahedra.
    pub tets: Option<u64>,
    /// Triangulation time only, seconds.
    pub seconds: f64,
}

/// The last stdout line that is a JSON object with a numeric `seconds`.
pub fn parse_ours(stdout: &str) -> Option<OursLine> {
    stdout
        .lines()
        .rev()
        .filter(|l| l.trim_start().starts_with('{'))
        .find_map(|l| serde_json::from_str::<OursLine>(l.trim()).ok())
}

/// One configuration's result (`None` fields are "n/a").
#[derive(Debug, Default, Clone, Serialize)]
struct Timing {
    median_s: Option<f64>,
    runs_s: Vec<f64>,
    /// Whole-process wall seconds per run (start-up, input parsing and output included).
    process_wall_s: Vec<f64>,
    maxrss_bytes: Option<u64>,
    tets: Option<u64>,
    points: Option<u64>,
    distinct: Option<u64>,
    note: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
struct SetResult {
    name: String,
    role: Role,
    n: usize,
    xyz: String,
    bin: String,
    cgal_seq: Timing,
    cgal_par: Timing,
    /// The TBB binary's own sequential median (same code as cgal_seq, other build): a drift check.
    cgal_seq_in_tbb_build_s: Option<f64>,
    ours_seq: Timing,
    ours_par: Timing,
    ratio_ours_seq_over_cgal_seq: Option<f64>,
    ratio_ours_par_over_cgal_seq: Option<f64>,
    checks: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
struct Report {
    quick: bool,
    runs: usize,
    par_threads: usize,
    cores: usize,
    cgal_version: Option<String>,
    cgal_tbb_built: bool,
    notes: Vec<String>,
    sets: Vec<SetResult>,
    memory_note: String,
    targets: Vec<TargetResult>,
}

struct Bins {
    cgal_seq: Option<PathBuf>,
    cgal_tbb: Option<PathBuf>,
    ours: Option<PathBuf>,
}

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() == 0 }
}

/// `apt-get update && apt-get install -y PKGS` (through sudo when not root).
fn apt_install(pkgs: &[&str]) -> Result<()> {
    let run = |args: &[&str]| -> Result<()> {
        let (prog, pre): (&str, &[&str]) = if is_root() {
            ("apt-get", &[])
        } else {
            ("sudo", &["apt-get"])
        };
        let sudo = if is_root() { "" } else { "sudo " };
        eprintln!("$ {sudo}{}", args.join(" "));
        let st = Command::new(prog)
            .args(pre)
            .args(args.iter().skip(1))
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()?;
        if st.success() {
            Ok(())
        } else {
            Err(format!("`{}` failed ({st})", args.join(" ")).into())
        }
    };
    run(&["apt-get", "update"])?;
    let mut args = vec!["apt-get", "install", "-y"];
    args.extend_from_slice(pkgs);
    run(&args)
}

fn ensure_cgal(sh: &Shell, root: &Path, out: &Path, notes: &mut Vec<String>) -> Bins {
    let src = root.join("../shared/anchors/cgal_delaunay3.cpp");
    let seq = out.join("cgal_delaunay3");
    let tbb = out.join("cgal_delaunay3_tbb");
    let have_src = src.exists();
    let need = |bin: &Path| !bin.exists() || (have_src && newer(&src, bin));
    let mut bins = Bins {
        cgal_seq: None,
        cgal_tbb: None,
        ours: None,
    };
    if (need(&seq) || need(&tbb)) && !have_src {
        let msg = format!(
            "CGAL peer source {} not found (../shared absent?): CGAL binaries that are missing stay n/a",
            src.display()
        );
        eprintln!("warning: {msg}");
        notes.push(msg);
    }
    if need(&seq) && have_src {
        if !dpkg_has(sh, "libcgal-dev") {
            eprintln!(
                "CGAL is not installed (`dpkg -s libcgal-dev` failed): installing \
                 libcgal-dev libgmp-dev libmpfr-dev libtbb-dev g++ with apt-get ..."
            );
            if let Err(e) = apt_install(&[
                "libcgal-dev",
                "libgmp-dev",
                "libmpfr-dev",
                "libtbb-dev",
                "g++",
            ]) {
                let msg = format!(
                    "could not install CGAL ({e}); install libcgal-dev libgmp-dev libmpfr-dev by hand"
                );
                eprintln!("warning: {msg}");
                notes.push(msg);
            }
        }
        eprintln!("building the CGAL peer (sequential), ~20 s ...");
        let r = cmd!(
            sh,
            "g++ -O3 -DNDEBUG -std=c++17 {src} -o {seq} -lgmp -lmpfr"
        )
        .run();
        if let Err(e) = r {
            let msg = format!("CGAL sequential build failed: {e}");
            eprintln!("warning: {msg}");
            notes.push(msg);
        }
    }
    if seq.exists() {
        bins.cgal_seq = Some(seq);
    }
    if need(&tbb) && have_src {
        if !dpkg_has(sh, "libtbb-dev") {
            eprintln!(
                "TBB is not installed (`dpkg -s libtbb-dev` failed): installing libtbb-dev ..."
            );
            if let Err(e) = apt_install(&["libtbb-dev"]) {
                eprintln!("warning: could not install libtbb-dev: {e}");
            }
        }
        eprintln!("building the CGAL peer (TBB, Parallel_tag), ~30 s ...");
        let r = cmd!(
            sh,
            "g++ -O3 -DNDEBUG -std=c++17 -DCGAL_LINKED_WITH_TBB {src} -o {tbb} -lgmp -lmpfr -ltbb -ltbbmalloc"
        )
        .run();
        if let Err(e) = r {
            let msg = format!("CGAL TBB build failed ({e}): the CGAL par column is n/a");
            eprintln!("warning: {msg}");
            notes.push(msg);
        }
    }
    if tbb.exists() {
        bins.cgal_tbb = Some(tbb);
    }
    bins
}

fn build_ours(sh: &Shell, root: &Path, notes: &mut Vec<String>) -> Option<PathBuf> {
    let cargo = harness::cargo();
    eprintln!("building vcvt (release) ...");
    if let Err(e) = cmd!(sh, "{cargo} build --release -p vcvt").run() {
        let msg = format!("`cargo build --release -p vcvt` failed ({e}): our columns are n/a");
        eprintln!("warning: {msg}");
        notes.push(msg);
        return None;
    }
    let bin = harness::target_dir(root).join("release").join("vcvt");
    if bin.exists() {
        Some(bin)
    } else {
        notes.push(format!("{} missing after the build", bin.display()));
        None
    }
}

struct Ctx<'a> {
    root: &'a Path,
    timeout: Duration,
    quiet: QuietWait,
}

fn run_cgal(
    ctx: &Ctx<'_>,
    bin: &Path,
    file: &Path,
    runs: usize,
    threads: usize,
) -> (CgalOut, Option<Measured>, Option<String>) {
    let args = vec![
        file.display().to_string(),
        runs.to_string(),
        threads.to_string(),
    ];
    ctx.quiet.wait(&format!("CGAL (threads {threads})"));
    eprintln!("  $ {} {}", bin.display(), args.join(" "));
    match measure::run(bin, &args, ctx.root, ctx.timeout, true) {
        Ok(m) => {
            let parsed = parse_cgal(&m.stdout);
            let note = (!m.success()).then(|| failure_note(&m, "CGAL"));
            (parsed, Some(m), note)
        }
        Err(e) => (
            CgalOut::default(),
            None,
            Some(format!("could not start {}: {e}", bin.display())),
        ),
    }
}

fn run_ours(ctx: &Ctx<'_>, bin: &Path, file: &Path, runs: usize, threads: usize) -> Timing {
    let args = vec![
        "delaunay".to_string(),
        file.display().to_string(),
        "--threads".to_string(),
        threads.to_string(),
    ];
    let mut t = Timing::default();
    ctx.quiet.wait(&format!("ours (threads {threads})"));
    for r in 0..runs {
        eprintln!(
            "  $ {} {}   (run {}/{runs})",
            bin.display(),
            args.join(" "),
            r + 1
        );
        let m = match measure::run(bin, &args, ctx.root, ctx.timeout, true) {
            Ok(m) => m,
            Err(e) => {
                t.note = Some(format!("could not start {}: {e}", bin.display()));
                break;
            }
        };
        if !m.success() {
            t.note = Some(failure_note(&m, "ours"));
            break;
        }
        let Some(line) = parse_ours(&m.stdout) else {
            t.note = Some(
                "ours: no JSON line {\"points\",\"distinct\",\"tets\",\"seconds\"} on stdout"
                    .to_string(),
            );
            break;
        };
        t.runs_s.push(line.seconds);
        t.process_wall_s.push(m.wall_s);
        t.maxrss_bytes = Some(t.maxrss_bytes.unwrap_or(0).max(m.maxrss_bytes));
        t.tets = line.tets;
        t.points = line.points;
        t.distinct = line.distinct;
    }
    if t.note.is_some() {
        // a failing configuration is n/a as a whole, not a median of the runs that happened to work
        t.runs_s.clear();
        t.maxrss_bytes = None;
    }
    t.median_s = median(&t.runs_s);
    if let Some(n) = &t.note {
        eprintln!("  -> n/a: {n}");
    }
    t
}

/// What one point set's runs need besides the set.
struct SetRun<'a> {
    ctx: Ctx<'a>,
    bins: Bins,
    runs: usize,
    /// Threads of the parallel runs.
    par: usize,
    pts_dir: PathBuf,
}

/// What peak RSS means in the report.
const MEMORY_NOTE: &str = "peak RSS (ru_maxrss via wait4) of the whole process, divided by N; nothing is \
        subtracted: it includes the executable, the parsed input (our .xyz text parse, CGAL's .bin \
        buffer plus its Point_3 copy) and the triangulation; ours = max over the T=1 and T=par runs";

/// Runs the benchmark; prints the table and writes `OUT/delaunay.json`.
pub fn delaunay(args: &DelaunayArgs) -> Result<()> {
    if args.runs == 0 {
        return Err("--runs must be at least 1".into());
    }
    let root = workspace_root();
    let out = harness::under_root(&root, &args.out);
    let pts_dir = out.join("points");
    std::fs::create_dir_all(&pts_dir)?;
    let sh = Shell::new()?;
    sh.change_dir(&root);

    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let par = args.threads.unwrap_or(cores).max(1);
    let mut notes = Vec::new();

    let mut bins = ensure_cgal(&sh, &root, &out, &mut notes);
    bins.ours = match &args.ours_bin {
        Some(b) => Some(harness::under_root(&root, b)),
        None => build_ours(&sh, &root, &mut notes),
    };

    let mut sets: Vec<SetSpec> = specs(args.quick);
    if !args.only.is_empty() {
        sets.retain(|s| args.only.iter().any(|o| s.name.contains(o.as_str())));
        if sets.is_empty() {
            return Err("--only matched no point set".into());
        }
    }

    let run = SetRun {
        ctx: Ctx {
            root: &root,
            timeout: Duration::from_secs(args.timeout_s),
            quiet: QuietWait::new(&root, !args.no_wait),
        },
        bins,
        runs: args.runs,
        par,
        pts_dir,
    };
    let mut results = Vec::new();
    let mut cgal_version = None;
    for spec in &sets {
        results.push(run_set(&run, spec, &mut cgal_version)?);
    }
    let targets = targets_of(&results, args.quick, par);
    let report = Report {
        quick: args.quick,
        runs: args.runs,
        par_threads: par,
        cores,
        cgal_version,
        cgal_tbb_built: run.bins.cgal_tbb.is_some(),
        notes,
        sets: results,
        memory_note: MEMORY_NOTE.to_string(),
        targets,
    };
    print!("{}", report_text(&report));
    let json_path = out.join("delaunay.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&report)? + "\n")?;
    println!("wrote {}", json_path.display());
    Ok(())
}

/// One point set: written as .xyz and .bin, then CGAL seq and par, ours seq and par, and the
/// cross-checks.
fn run_set(
    run: &SetRun<'_>,
    spec: &SetSpec,
    cgal_version: &mut Option<String>,
) -> Result<SetResult> {
    let pts = generate(spec.kind);
    let n = pts.len();
    let xyz = run.pts_dir.join(format!("{}.xyz", spec.stem));
    let bin = run.pts_dir.join(format!("{}.bin", spec.stem));
    eprintln!(
        "\n== {} (N = {n}): writing {} and .bin",
        spec.name,
        xyz.display()
    );
    points::write_xyz(&xyz, &pts)?;
    points::write_bin(&bin, &pts)?;
    drop(pts);

    let mut checks = Vec::new();
    let (cgal_seq, cgal_cells) = cgal_seq_timing(run, &bin, cgal_version, &mut checks);
    let (cgal_par, cgal_seq_tbb) = cgal_par_timing(run, &bin, &mut checks);
    cgal_drift_checks(cgal_seq_tbb, &cgal_seq, &cgal_par, &mut checks);
    let (ours_seq, ours_par) = if let Some(b) = &run.bins.ours {
        let s = run_ours(&run.ctx, b, &xyz, run.runs, 1);
        let p = run_ours(&run.ctx, b, &xyz, run.runs, run.par);
        (s, p)
    } else {
        let t = Timing {
            note: Some("vcvt not built".to_string()),
            ..Timing::default()
        };
        (t.clone(), t)
    };
    let par_label = format!("ours par({})", run.par);
    for (label, t) in [("ours seq", &ours_seq), (par_label.as_str(), &ours_par)] {
        ours_checks(label, t, n, spec.kind, cgal_cells, &mut checks);
    }
    checks.extend(run.ctx.quiet.take_busy());
    for c in &checks {
        eprintln!("  check: {c}");
    }
    Ok(SetResult {
        name: spec.name.clone(),
        role: spec.role,
        n,
        xyz: xyz.display().to_string(),
        bin: bin.display().to_string(),
        ratio_ours_seq_over_cgal_seq: ratio(ours_seq.median_s, cgal_seq.median_s),
        ratio_ours_par_over_cgal_seq: ratio(ours_par.median_s, cgal_seq.median_s),
        cgal_seq,
        cgal_par,
        cgal_seq_in_tbb_build_s: cgal_seq_tbb,
        ours_seq,
        ours_par,
        checks,
    })
}

/// CGAL's sequential build on `bin`: its timing and its finite cell count.
fn cgal_seq_timing(
    run: &SetRun<'_>,
    bin: &Path,
    cgal_version: &mut Option<String>,
    checks: &mut Vec<String>,
) -> (Timing, Option<u64>) {
    let mut cgal_seq = Timing::default();
    let Some(b) = &run.bins.cgal_seq else {
        cgal_seq.note = Some("CGAL peer not built".to_string());
        return (cgal_seq, None);
    };
    let (o, m, note) = run_cgal(&run.ctx, b, bin, run.runs, 1);
    *cgal_version = cgal_version.take().or(o.version.clone());
    cgal_seq.median_s = if note.is_none() { o.seq_median } else { None };
    cgal_seq.maxrss_bytes = m.as_ref().map(|m| m.maxrss_bytes);
    cgal_seq.process_wall_s = m.iter().map(|m| m.wall_s).collect();
    cgal_seq.tets = o.finite_cells;
    cgal_seq.distinct = o.vertices;
    cgal_seq.note = note.or_else(|| {
        o.seq_median
            .is_none()
            .then(|| "no RESULT cgal_seq line".to_string())
    });
    if o.invalid {
        checks.push("CGAL's is_valid() failed".to_string());
    }
    (cgal_seq, o.finite_cells)
}

/// CGAL's TBB build on `bin`: its parallel timing and its own sequential median.
fn cgal_par_timing(
    run: &SetRun<'_>,
    bin: &Path,
    checks: &mut Vec<String>,
) -> (Timing, Option<f64>) {
    let mut cgal_par = Timing::default();
    let Some(b) = &run.bins.cgal_tbb else {
        cgal_par.note = Some("CGAL TBB build missing".to_string());
        return (cgal_par, None);
    };
    let par = run.par;
    let (o, m, note) = run_cgal(&run.ctx, b, bin, run.runs, par);
    match (note, o.par_median) {
        (None, Some((th, med))) => {
            cgal_par.median_s = Some(med);
            if th != par {
                checks.push(format!("CGAL par ran {th} threads, asked {par}"));
            }
        }
        (note, _) => {
            cgal_par.note = Some(note.unwrap_or_else(|| "no RESULT cgal_par line".to_string()))
        }
    }
    cgal_par.maxrss_bytes = m.map(|m| m.maxrss_bytes);
    cgal_par.tets = o.finite_cells;
    (cgal_par, o.seq_median)
}

/// The signs of a busy machine: the two CGAL builds' sequential medians apart, or CGAL par
/// slower than seq.
fn cgal_drift_checks(
    cgal_seq_tbb: Option<f64>,
    cgal_seq: &Timing,
    cgal_par: &Timing,
    checks: &mut Vec<String>,
) {
    if let (Some(a), Some(b)) = (cgal_seq_tbb, cgal_seq.median_s) {
        if (a - b).abs() > 0.2 * a.min(b) {
            checks.push(format!(
                "CGAL seq medians of the two builds differ by more than 20 % ({b:.3} s, \
                 {a:.3} s in the TBB build): the machine was probably busy; rerun"
            ));
        }
    }
    if let (Some(p), Some(q)) = (cgal_par.median_s, cgal_seq.median_s) {
        if p > q {
            checks.push(format!(
                "CGAL par ({p:.3} s) slower than CGAL seq ({q:.3} s): the machine was probably \
                 busy (TBB threads spin under contention); rerun when it is idle"
            ));
        }
    }
}

/// Our run's point counts, and its tetrahedra against CGAL's where the triangulation is unique.
fn ours_checks(
    label: &str,
    t: &Timing,
    n: usize,
    kind: Kind,
    cgal_cells: Option<u64>,
    checks: &mut Vec<String>,
) {
    if t.median_s.is_none() {
        return;
    }
    if let Some(p) = t.points {
        if p != n as u64 {
            checks.push(format!("{label}: points={p}, expected {n}"));
        }
    }
    if let Some(d) = t.distinct {
        if d != n as u64 {
            checks.push(format!("{label}: distinct={d}, expected {n}"));
        }
    }
    // Uniform random points are in general position: the triangulation is unique.
    if matches!(kind, Kind::Uniform { .. }) {
        if let (Some(a), Some(c)) = (t.tets, cgal_cells) {
            if a != c {
                checks.push(format!("{label}: {a} tets, CGAL {c}"));
            }
        }
    }
}

/// The speed and memory targets.
fn targets_of(results: &[SetResult], quick: bool, par: usize) -> Vec<TargetResult> {
    let by_role = |r: Role| results.iter().find(|s| s.role == r);
    let mut targets = Vec::new();
    let tag = if quick {
        " [--quick sizes: indicative only]"
    } else {
        ""
    };
    if let Some(l) = by_role(Role::Large) {
        targets.push(target(
            format!("{}: ours seq <= 0.8 x CGAL seq{tag}", l.name),
            l.ratio_ours_seq_over_cgal_seq,
            0.8,
        ));
        targets.push(target(
            format!("{}: ours par({par}) <= 0.6 x CGAL seq{tag}", l.name),
            l.ratio_ours_par_over_cgal_seq,
            0.6,
        ));
    }
    let u250 = by_role(Role::Uniform250k);
    for r in [Role::Bcc, Role::Grid] {
        if let Some(s) = by_role(r) {
            targets.push(target(
                format!("{}: ours seq <= 1.0 x CGAL seq{tag}", s.name),
                s.ratio_ours_seq_over_cgal_seq,
                1.0,
            ));
            if let Some(u) = u250 {
                targets.push(target(
                    format!("{}: ours seq <= 2 x ours seq on {}{tag}", s.name, u.name),
                    ratio(s.ours_seq.median_s, u.ours_seq.median_s),
                    2.0,
                ));
            }
        }
    }
    if let Some(l) = by_role(Role::Large) {
        let ours_max = match (l.ours_seq.maxrss_bytes, l.ours_par.maxrss_bytes) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
        targets.push(target(
            format!("{}: ours peak RSS <= 300 bytes/point{tag}", l.name),
            ours_max.map(|b| b as f64 / l.n as f64),
            300.0,
        ));
    }
    targets
}

/// The printed report: the table, per-set tets, notes and checks, memory, targets, notes.
fn report_text(report: &Report) -> String {
    let (par, results) = (report.par_threads, &report.sets);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\n3D Delaunay, median of {} run(s), triangulation seconds only; par = {par} threads ({} cores){}",
        report.runs,
        report.cores,
        if report.quick { "; --quick sizes" } else { "" }
    );
    let _ = writeln!(
        s,
        "CGAL {} (Epick, range insertion); ours = target/release/vcvt delaunay FILE.xyz --threads T",
        report.cgal_version.as_deref().unwrap_or("n/a")
    );
    let header = [
        "point set".to_string(),
        "N".to_string(),
        "CGAL seq s".to_string(),
        format!("CGAL par({par}) s"),
        "ours seq s".to_string(),
        format!("ours par({par}) s"),
        "ours-seq/CGAL-seq".to_string(),
        "ours-par/CGAL-seq".to_string(),
    ];
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|r| {
            vec![
                r.name.clone(),
                r.n.to_string(),
                fmt_s(r.cgal_seq.median_s),
                fmt_s(r.cgal_par.median_s),
                fmt_s(r.ours_seq.median_s),
                fmt_s(r.ours_par.median_s),
                fmt_ratio(r.ratio_ours_seq_over_cgal_seq),
                fmt_ratio(r.ratio_ours_par_over_cgal_seq),
            ]
        })
        .collect();
    s.push_str(&harness::markdown_table(&header, &rows));
    let _ = writeln!(s);
    for r in results {
        set_lines(&mut s, r);
    }
    if let Some(l) = results.iter().find(|s| s.role == Role::Large) {
        memory_lines(&mut s, l, &report.memory_note);
    }
    s.push_str(&harness::format_targets(&report.targets));
    for n in &report.notes {
        let _ = writeln!(s, "note: {n}");
    }
    s
}

/// One set's tetrahedron counts, n/a notes and failed checks.
fn set_lines(s: &mut String, r: &SetResult) {
    let cs = |t: &Timing| t.tets.map_or("n/a".to_string(), |x| x.to_string());
    let _ = writeln!(
        s,
        "{}: tets CGAL {} / ours seq {} / ours par {}{}",
        r.name,
        cs(&r.cgal_seq),
        cs(&r.ours_seq),
        cs(&r.ours_par),
        r.cgal_seq_in_tbb_build_s.map_or(String::new(), |x| format!(
            "; CGAL seq in the TBB build {x:.3} s"
        )),
    );
    for (what, t) in [
        ("CGAL seq", &r.cgal_seq),
        ("CGAL par", &r.cgal_par),
        ("ours seq", &r.ours_seq),
        ("ours par", &r.ours_par),
    ] {
        if let Some(n) = &t.note {
            let _ = writeln!(s, "  {what} n/a: {n}");
        }
    }
    for c in &r.checks {
        let _ = writeln!(s, "  CHECK: {c}");
    }
}

/// Peak RSS of each configuration on the large set.
fn memory_lines(s: &mut String, l: &SetResult, memory_note: &str) {
    let _ = writeln!(s, "\nmemory on {} (N = {}): {memory_note}", l.name, l.n);
    for (what, t) in [
        ("CGAL seq", &l.cgal_seq),
        ("CGAL par", &l.cgal_par),
        ("ours seq", &l.ours_seq),
        ("ours par", &l.ours_par),
    ] {
        let v = t.maxrss_bytes.map_or("n/a".to_string(), |b| {
            format!(
                "{:.1} MiB = {:.0} bytes/point",
                b as f64 / (1u64 << 20) as f64,
                b as f64 / l.n as f64
            )
        });
        let _ = writeln!(s, "  {what:<9} {v}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CGAL_TBB: &str = "CGAL 5.5.1, N=100000
  seq run 0: 0.5522 s (cpu 0.5520 s)  (vertices 100000, finite cells 672079, valid=1)
  seq run 1: 0.6001 s (cpu 0.6000 s)  (vertices 100000, finite cells 672079, valid=-1)
RESULT cgal_seq N=100000 median=0.6001
  par(2 thr) run 0: 0.4965 s (cpu 0.9842 s)  (vertices 100000, finite cells 672079)
RESULT cgal_par2 N=100000 median=0.4681
";

    #[test]
    fn parses_the_cgal_program() {
        let o = parse_cgal(CGAL_TBB);
        assert_eq!(o.version.as_deref(), Some("5.5.1"));
        assert_eq!(o.seq_median, Some(0.6001));
        assert_eq!(o.par_median, Some((2, 0.4681)));
        assert_eq!(o.finite_cells, Some(672_079));
        assert_eq!(o.vertices, Some(100_000));
        assert!(!o.invalid);
        let bad = parse_cgal("  seq run 0: 1 s (cpu 1 s)  (vertices 5, finite cells 2, valid=0)\n");
        assert!(bad.invalid);
        assert_eq!(parse_cgal("").seq_median, None);
    }

    #[test]
    fn parses_our_json_line() {
        let out =
            "some log\n{\"points\":10,\"distinct\":10,\"tets\":31,\"seconds\":0.25,\"extra\":1}\n";
        let l = parse_ours(out).unwrap();
        assert_eq!(l.points, Some(10));
        assert_eq!(l.tets, Some(31));
        assert_eq!(l.seconds, 0.25);
        assert!(parse_ours("").is_none());
        assert!(parse_ours("{\"points\": 3}\n").is_none());
        assert!(parse_ours("not json\n").is_none());
    }

    #[test]
    fn set_sizes() {
        let n = |q| -> Vec<usize> {
            specs(q)
                .iter()
                .map(|s| match s.kind {
                    Kind::Uniform { n, .. } => n,
                    Kind::Bcc { m, .. } => 2 * m * m * m,
                    Kind::Grid { m, .. } => m * m * m,
                })
                .collect()
        };
        assert_eq!(n(false), vec![1_000_000, 250_000, 250_000, 250_047]);
        assert_eq!(n(true), vec![100_000, 31_250, 31_250, 32_768]);
        assert_eq!(human(1_000_000), "1M");
        assert_eq!(human(250_000), "250k");
    }
}
