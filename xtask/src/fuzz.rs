//! `cargo xtask fuzz [TARGET] --iters N`: a mutation fuzzer on the stable toolchain for the
//! targets of the `vcvt-fuzz` crate (`fuzz/src/`; see `fuzz/README.md`).
//!
//! Per target: the kept crash inputs (`fuzz/crashes/<target>/`) and the corpus
//! (`fuzz/corpus/<target>/`) are run first, then `N` mutants of the pool (the corpus plus every
//! input whose outcome class was new). Mutations are stacked byte edits: bit flips, byte and
//! integer overwrites, inserts and deletes, the format's keywords, interesting numbers
//! (`1e308`, `nan`, `-0`, `4294967296`, ...) in place of a number, copies of a range, splices
//! with another input, very long runs of one byte.
//!
//! A crash is a panic (caught), an oracle failure ([`Verdict::Fail`]) or a hang (one execution
//! over `--timeout-ms`, seen by a watchdog; the campaign of that target stops there). Each new
//! kind of crash is minimised (chunk deletion while the same kind persists) and saved under
//! `fuzz/crashes/<target>/` as `<kind>-<hash>.bin` with a `.txt` account beside it. The exit
//! status is non-zero when any crash was seen.

use std::collections::{HashMap, HashSet};
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use regularity::rng::SplitMix64;
use vcvt_fuzz::{class_of, Target, Verdict};

use crate::harness::{under_root, workspace_root, Result};

/// `cargo xtask fuzz` options.
#[derive(Debug, clap::Args)]
pub struct FuzzArgs {
    /// The target (all when omitted; `--list` names them).
    pub target: Option<String>,
    /// Mutated executions per target (after the crash files and the corpus).
    #[arg(long, default_value_t = 10_000)]
    pub iters: u64,
    /// Seed of the mutator (the same seed repeats the same run).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Time limit of one execution, in milliseconds (a longer one is a hang).
    #[arg(long, default_value_t = 2000)]
    pub timeout_ms: u64,
    /// Largest input the mutator makes, in bytes.
    #[arg(long, default_value_t = 1 << 16)]
    pub max_len: usize,
    /// Save up to this many new inputs (of new outcome classes, 4 KiB at most) per target
    /// into `fuzz/corpus/<target>/`.
    #[arg(long, default_value_t = 0)]
    pub keep: usize,
    /// Only run the crash files and the corpus (no mutation).
    #[arg(long)]
    pub replay: bool,
    /// List the targets and exit.
    #[arg(long)]
    pub list: bool,
    /// The fuzz folder (relative to the workspace root).
    #[arg(long, default_value = "fuzz")]
    pub dir: PathBuf,
}

/// Crash files kept per kind of crash, and per target and run.
const KEEP_PER_KIND: usize = 2;
const KEEP_PER_RUN: usize = 12;
/// Inputs held in the mutation pool at most.
const POOL_MAX: usize = 512;
/// Executions a minimisation may spend.
const MINIMISE_BUDGET: usize = 400;

/// `cargo xtask fuzz`.
pub fn fuzz(args: &FuzzArgs) -> Result<()> {
    let all = vcvt_fuzz::targets();
    if args.list {
        for t in &all {
            println!("{:8} {}", t.name, t.about);
        }
        return Ok(());
    }
    let chosen: Vec<Target> = match &args.target {
        None => all,
        Some(name) => match all.iter().find(|t| t.name == name) {
            Some(t) => vec![*t],
            None => return Err(format!("no fuzz target {name:?} (see --list)").into()),
        },
    };
    let dir = under_root(&workspace_root(), &args.dir);
    install_quiet_hook();
    let start = Instant::now();
    let mut failed = Vec::new();
    for t in chosen {
        let r = campaign(t, args, &dir)?;
        println!("{}", r.line());
        if r.crashes > 0 || r.hung {
            failed.push(t.name);
        }
    }
    println!("fuzz: {:.1} s in all", start.elapsed().as_secs_f64());
    if failed.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "crashes in {} (inputs under {}/crashes/)",
            failed.join(", "),
            dir.display()
        )
        .into())
    }
}

// ---------------------------------------------------------------------------------------------
// panics

thread_local! {
    /// The last panic's message and place on this thread (set by the quiet hook).
    static LAST_PANIC: std::cell::RefCell<String> = const { std::cell::RefCell::new(String::new()) };
}

/// A panic hook that records the message and place instead of printing them.
fn install_quiet_hook() {
    panic::set_hook(Box::new(|info| {
        let msg = if let Some(s) = info.payload().downcast_ref::<&str>() {
            (*s).to_string()
        } else if let Some(s) = info.payload().downcast_ref::<String>() {
            s.clone()
        } else {
            "a panic".to_string()
        };
        let at = info
            .location()
            .map(|l| format!("{}:{}", l.file(), l.line()))
            .unwrap_or_default();
        LAST_PANIC.with(|p| *p.borrow_mut() = format!("panic at {at}: {msg}"));
    }));
}

/// What one execution did.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Outcome {
    /// Passed, with its outcome class.
    Pass(String),
    /// Crashed: a panic or an oracle failure, with the message.
    Crash { kind: &'static str, message: String },
}

impl Outcome {
    /// The kind of a crash (panic place or oracle message, numbers blanked).
    fn signature(&self) -> Option<String> {
        match self {
            Outcome::Pass(_) => None,
            Outcome::Crash { kind, message } => Some(format!("{kind}: {}", class_of(message))),
        }
    }
}

/// Runs the target once, catching a panic.
fn execute(t: &Target, input: &[u8]) -> Outcome {
    match panic::catch_unwind(AssertUnwindSafe(|| (t.run)(input))) {
        Ok(Verdict::Pass(c)) => Outcome::Pass(c),
        Ok(Verdict::Fail(message)) => Outcome::Crash {
            kind: "fail",
            message,
        },
        Err(_) => Outcome::Crash {
            kind: "panic",
            message: LAST_PANIC.with(|p| p.borrow().clone()),
        },
    }
}

// ---------------------------------------------------------------------------------------------
// a campaign

/// The figures of one target's campaign.
#[derive(Debug, Default)]
struct Report {
    name: &'static str,
    execs: u64,
    seconds: f64,
    pool: usize,
    classes: usize,
    crashes: u64,
    /// Crashes of the kept crash files (counted in `crashes` too).
    replayed: u64,
    kinds: Vec<String>,
    saved: Vec<PathBuf>,
    kept: usize,
    hung: bool,
}

impl Report {
    /// The summary line.
    fn line(&self) -> String {
        let mut s = format!(
            "fuzz {}: {} execs in {:.1} s ({:.0} exec/s), {} outcome classes, pool {}, {} crashes",
            self.name,
            self.execs,
            self.seconds,
            self.execs as f64 / self.seconds.max(1e-9),
            self.classes,
            self.pool,
            self.crashes,
        );
        if self.replayed > 0 {
            s.push_str(&format!(" ({} of them kept crash files)", self.replayed));
        }
        if self.hung {
            s.push_str(" (stopped by a hang)");
        }
        if self.kept > 0 {
            s.push_str(&format!(", {} inputs added to the corpus", self.kept));
        }
        for k in &self.kinds {
            s.push_str(&format!("\n  crash kind: {k}"));
        }
        for p in &self.saved {
            s.push_str(&format!("\n  saved: {}", p.display()));
        }
        s
    }
}

/// State shared with the watchdog: when the current execution started (ms since the
/// campaign's start, 0 when idle) and its input.
struct Shared {
    started_ms: AtomicU64,
    input: Mutex<Vec<u8>>,
}

/// Runs one target's campaign on its own thread under a watchdog.
fn campaign(t: Target, args: &FuzzArgs, dir: &Path) -> Result<Report> {
    let shared = Arc::new(Shared {
        started_ms: AtomicU64::new(0),
        input: Mutex::new(Vec::new()),
    });
    let epoch = Instant::now();
    let worker = {
        let (shared, dir) = (shared.clone(), dir.to_path_buf());
        let opts = Opts::of(args);
        std::thread::Builder::new()
            .name(format!("fuzz-{}", t.name))
            .stack_size(8 << 20)
            .spawn(move || {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build();
                match pool {
                    Ok(pool) => pool.install(|| Fuzzer::new(t, opts, &dir, &shared, epoch).run()),
                    Err(e) => Err(e.to_string()),
                }
            })?
    };
    let limit = args.timeout_ms.max(1);
    loop {
        if worker.is_finished() {
            return match worker.join() {
                Ok(r) => r.map_err(Into::into),
                Err(_) => Err("the fuzz thread died".into()),
            };
        }
        std::thread::sleep(Duration::from_millis(20));
        let s = shared.started_ms.load(Ordering::Acquire);
        let now = epoch.elapsed().as_millis() as u64;
        if s > 0 && now > s + limit {
            let input = shared.input.lock().map(|i| i.clone()).unwrap_or_default();
            let path = save_crash(
                t,
                dir,
                "hang",
                &input,
                &format!("one execution ran over {limit} ms"),
            )?;
            // The stuck thread cannot be stopped: it is left behind; the next target goes on.
            return Ok(Report {
                name: t.name,
                execs: 0,
                crashes: 1,
                hung: true,
                kinds: vec![format!("hang: over {limit} ms")],
                saved: vec![path],
                ..Report::default()
            });
        }
    }
}

/// The options a fuzz thread needs.
#[derive(Clone, Copy, Debug)]
struct Opts {
    iters: u64,
    seed: u64,
    max_len: usize,
    keep: usize,
    replay: bool,
}

impl Opts {
    fn of(a: &FuzzArgs) -> Opts {
        Opts {
            iters: a.iters,
            seed: a.seed,
            max_len: a.max_len.max(1),
            keep: a.keep,
            replay: a.replay,
        }
    }
}

/// One target's fuzzing loop.
struct Fuzzer<'a> {
    t: Target,
    opts: Opts,
    dir: &'a Path,
    shared: &'a Shared,
    epoch: Instant,
    rng: SplitMix64,
    pool: Vec<Vec<u8>>,
    classes: HashSet<String>,
    kinds: HashMap<String, usize>,
    report: Report,
    /// Running the kept crash files (their kinds are not saved again).
    replaying: bool,
}

impl<'a> Fuzzer<'a> {
    fn new(t: Target, opts: Opts, dir: &'a Path, shared: &'a Shared, epoch: Instant) -> Self {
        let seed = opts.seed ^ t.name.bytes().fold(0xcbf2_9ce4_8422_2325u64, fnv_step);
        Fuzzer {
            t,
            opts,
            dir,
            shared,
            epoch,
            rng: SplitMix64::new(seed),
            pool: Vec::new(),
            classes: HashSet::new(),
            kinds: HashMap::new(),
            report: Report {
                name: t.name,
                ..Report::default()
            },
            replaying: false,
        }
    }

    /// Crash files, the corpus, then the mutants.
    fn run(mut self) -> std::result::Result<Report, String> {
        let start = Instant::now();
        let crashes = read_dir_files(&self.dir.join("crashes").join(self.t.name));
        let corpus = read_dir_files(&self.dir.join("corpus").join(self.t.name));
        // A kind of crash that a kept file shows is not saved again.
        self.replaying = true;
        for input in &crashes {
            self.once(input.clone())?;
        }
        self.replaying = false;
        for input in &corpus {
            self.once(input.clone())?;
        }
        if self.pool.is_empty() {
            self.pool.push(Vec::new());
        }
        let mut last = Instant::now();
        for i in 0..if self.opts.replay { 0 } else { self.opts.iters } {
            let parent = self.rng.below(self.pool.len());
            let child = self.mutant(parent);
            self.once(child)?;
            if last.elapsed() > Duration::from_secs(30) {
                last = Instant::now();
                eprintln!(
                    "fuzz {}: {} / {} ({:.0} exec/s), {} crashes",
                    self.t.name,
                    i + 1,
                    self.opts.iters,
                    self.report.execs as f64 / start.elapsed().as_secs_f64(),
                    self.report.crashes
                );
            }
        }
        self.report.seconds = start.elapsed().as_secs_f64();
        self.report.pool = self.pool.len();
        self.report.classes = self.classes.len();
        Ok(self.report)
    }

    /// Runs the target under the watchdog's eye.
    fn timed(&mut self, input: &[u8]) -> Outcome {
        if let Ok(mut i) = self.shared.input.lock() {
            i.clear();
            i.extend_from_slice(input);
        }
        let now = self.epoch.elapsed().as_millis() as u64;
        self.shared.started_ms.store(now.max(1), Ordering::Release);
        let o = execute(&self.t, input);
        self.shared.started_ms.store(0, Ordering::Release);
        self.report.execs += 1;
        o
    }

    /// One execution and its bookkeeping: new classes join the pool, crashes are kept.
    fn once(&mut self, input: Vec<u8>) -> std::result::Result<(), String> {
        let o = self.timed(&input);
        match (&o, o.signature()) {
            (Outcome::Pass(class), _) => {
                if self.classes.insert(class.clone()) {
                    self.keep(&input);
                    if self.pool.len() < POOL_MAX {
                        self.pool.push(input);
                    } else {
                        let k = self.rng.below(POOL_MAX);
                        self.pool[k] = input;
                    }
                }
            }
            (Outcome::Crash { kind, message }, Some(sig)) => {
                self.report.crashes += 1;
                let seen = {
                    let n = self.kinds.entry(sig.clone()).or_insert(0);
                    *n += 1;
                    *n
                };
                if seen == 1 {
                    self.report.kinds.push(sig.clone());
                }
                if self.replaying {
                    self.report.replayed += 1;
                    self.kinds.insert(sig.clone(), KEEP_PER_KIND);
                } else if seen <= KEEP_PER_KIND && self.report.saved.len() < KEEP_PER_RUN {
                    let small = if seen == 1 {
                        self.minimise(input, &sig)
                    } else {
                        input
                    };
                    // The account is of the saved (minimised) input.
                    let count = self.report.execs;
                    let message = match self.timed(&small) {
                        Outcome::Crash { message, .. } => message,
                        Outcome::Pass(_) => message.clone(),
                    };
                    self.report.execs = count;
                    let mut text = format!("{message}\n");
                    if let Some(d) = self.t.describe {
                        text.push_str(&d(&small));
                    }
                    let path = save_crash(self.t, self.dir, kind, &small, &text)
                        .map_err(|e| e.to_string())?;
                    self.report.saved.push(path);
                }
            }
            (Outcome::Crash { .. }, None) => {}
        }
        Ok(())
    }

    /// Saves a small input of a new class into the corpus (up to `--keep` per run).
    fn keep(&mut self, input: &[u8]) {
        if self.report.kept >= self.opts.keep || input.len() > 4096 || self.report.execs < 2 {
            return;
        }
        let dir = self.dir.join("corpus").join(self.t.name);
        let path = dir.join(format!("kept-{:016x}", hash(input)));
        if std::fs::create_dir_all(&dir).is_ok()
            && !path.exists()
            && std::fs::write(&path, input).is_ok()
        {
            self.report.kept += 1;
        }
    }

    /// A smaller input with the same crash signature: deletes chunks, halving their size.
    fn minimise(&mut self, mut input: Vec<u8>, sig: &str) -> Vec<u8> {
        let mut budget = MINIMISE_BUDGET;
        let mut chunk = input.len().div_ceil(2);
        while chunk > 0 && budget > 0 {
            let mut at = 0;
            while at < input.len() && budget > 0 {
                let mut cut = input.clone();
                cut.drain(at..(at + chunk).min(input.len()));
                budget -= 1;
                let count = self.report.execs;
                let same = self.timed(&cut).signature().as_deref() == Some(sig);
                self.report.execs = count; // minimisation is not counted as fuzzing
                if same {
                    input = cut;
                } else {
                    at += chunk;
                }
            }
            chunk /= 2;
        }
        input
    }

    /// A mutant of pool entry `parent`: 1 to 8 stacked edits.
    fn mutant(&mut self, parent: usize) -> Vec<u8> {
        let mut m = Mutator {
            rng: &mut self.rng,
            dict: self.t.dict,
            max_len: self.opts.max_len,
        };
        let mut x = self.pool[parent].clone();
        let other = m.rng.below(self.pool.len());
        let edits = 1 + m.rng.below(8);
        for _ in 0..edits {
            m.edit(&mut x, &self.pool[other]);
        }
        x.truncate(self.opts.max_len);
        x
    }
}

// ---------------------------------------------------------------------------------------------
// the mutator

/// Bytes that matter to text formats.
const BYTES: &[u8] = b"\0\n\r\t #/,.-+eE0123456789()[]{}\":\xff\x80\x7f";
/// Integers written over the bytes (as 1, 2, 4 or 8 bytes, either endian).
const INTS: &[u64] = &[
    0,
    1,
    2,
    3,
    0x7f,
    0x80,
    0xff,
    0x7fff,
    0x8000,
    0xffff,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    0x7ff8_0000_0000_0000,
    0x7ff0_0000_0000_0000,
    0x7fc0_0000,
    0x7f80_0000,
    u64::MAX,
];

/// Stacked byte edits with the target's dictionary.
struct Mutator<'r> {
    rng: &'r mut SplitMix64,
    dict: &'static [&'static str],
    max_len: usize,
}

impl Mutator<'_> {
    /// A position in `0..=len`.
    fn at(&mut self, len: usize) -> usize {
        self.rng.below(len + 1)
    }

    /// A length for a range, small ones likely.
    fn span(&mut self) -> usize {
        let bits = self.rng.below(9);
        1 + self.rng.below(1 << bits)
    }

    /// One edit of `x`; `other` is a pool entry to splice with.
    fn edit(&mut self, x: &mut Vec<u8>, other: &[u8]) {
        let n = x.len();
        match self.rng.below(16) {
            0 | 1 if n > 0 => {
                let i = self.rng.below(n);
                x[i] ^= 1 << self.rng.below(8);
            }
            2 if n > 0 => {
                let i = self.rng.below(n);
                x[i] = BYTES[self.rng.below(BYTES.len())];
            }
            3 | 4 if n > 0 => {
                let a = self.rng.below(n);
                let b = (a + self.span()).min(n);
                x.drain(a..b);
            }
            5 => {
                let a = self.at(n);
                let k = 1 + self.rng.below(8);
                let bytes: Vec<u8> = (0..k).map(|_| BYTES[self.rng.below(BYTES.len())]).collect();
                x.splice(a..a, bytes);
            }
            6 | 7 if !self.dict.is_empty() => {
                let a = self.at(n);
                let tok = self.dict[self.rng.below(self.dict.len())].as_bytes();
                x.splice(a..a, tok.iter().copied());
            }
            8 | 9 => self.number(x),
            10 if n > 0 => {
                let a = self.rng.below(n);
                let b = (a + self.span()).min(n);
                let piece = x[a..b].to_vec();
                let at = self.at(n);
                x.splice(at..at, piece);
            }
            11 if !other.is_empty() => {
                let a = self.at(n);
                let b = self.rng.below(other.len());
                x.truncate(a);
                x.extend_from_slice(&other[b..]);
            }
            12 if n > 0 => self.integer(x),
            13 if self.rng.below(16) == 0 => {
                let a = self.at(n);
                let k = 1000 + self.rng.below(self.max_len.max(2000));
                let b = b"1 a(#\n0"[self.rng.below(7)];
                x.splice(a..a, std::iter::repeat_n(b, k));
            }
            14 if n > 0 => self.repeat_line(x),
            _ if n > 0 => {
                let i = self.rng.below(n);
                x[i] = self.rng.next_u64() as u8;
            }
            _ => x.extend_from_slice(b"0 0 0\n"),
        }
        x.truncate(self.max_len);
    }

    /// Puts an interesting number in place of the number around a random position (or
    /// inserts one).
    fn number(&mut self, x: &mut Vec<u8>) {
        let nums = vcvt_fuzz::readers::interesting_numbers();
        let tok = nums[self.rng.below(nums.len())].as_bytes();
        let is_num = |b: u8| b.is_ascii_digit() || b"+-.eE".contains(&b);
        let n = x.len();
        let i = self.at(n);
        let (mut a, mut b) = (i, i);
        while a > 0 && is_num(x[a - 1]) {
            a -= 1;
        }
        while b < n && is_num(x[b]) {
            b += 1;
        }
        x.splice(a..b, tok.iter().copied());
    }

    /// Writes an interesting integer over 1, 2, 4 or 8 bytes, little or big endian.
    fn integer(&mut self, x: &mut [u8]) {
        let v = INTS[self.rng.below(INTS.len())];
        let w = 1 << self.rng.below(4);
        let bytes = if self.rng.below(2) == 0 {
            v.to_le_bytes()
        } else {
            v.to_be_bytes()
        };
        let bytes = if bytes[0] == 0 && w < 8 {
            &bytes[8 - w..]
        } else {
            &bytes[..w]
        };
        let n = x.len();
        let a = self.rng.below(n);
        for (k, &b) in bytes.iter().enumerate() {
            if let Some(slot) = x.get_mut(a + k) {
                *slot = b;
            }
        }
    }

    /// Repeats one line of `x` up to a few hundred times (huge element counts, long files).
    fn repeat_line(&mut self, x: &mut Vec<u8>) {
        let n = x.len();
        let i = self.rng.below(n);
        let a = x[..i]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |k| k + 1);
        let b = x[i..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(n, |k| i + k + 1);
        let line = x[a..b].to_vec();
        if line.is_empty() {
            return;
        }
        let bits = self.rng.below(9);
        let times = 1 + self.rng.below(1 << bits);
        let room = self.max_len.saturating_sub(n) / line.len();
        let rep: Vec<u8> = line.repeat(times.min(room));
        x.splice(b..b, rep);
    }
}

// ---------------------------------------------------------------------------------------------
// files

/// One FNV-1a step.
fn fnv_step(h: u64, b: u8) -> u64 {
    (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
}

/// FNV-1a of the bytes (names of saved inputs).
fn hash(bytes: &[u8]) -> u64 {
    bytes.iter().copied().fold(0xcbf2_9ce4_8422_2325, fnv_step)
}

/// The regular files of a folder (not the `.txt` accounts), sorted by name; none if missing.
fn read_dir_files(dir: &Path) -> Vec<Vec<u8>> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut paths: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_none_or(|e| e != "txt" && e != "md"))
        .collect();
    paths.sort();
    paths.iter().filter_map(|p| std::fs::read(p).ok()).collect()
}

/// Saves a crash input as `crashes/<target>/<kind>-<hash>.bin` with `text` in a `.txt` beside.
fn save_crash(t: Target, dir: &Path, kind: &str, input: &[u8], text: &str) -> Result<PathBuf> {
    let d = dir.join("crashes").join(t.name);
    std::fs::create_dir_all(&d)?;
    let base = format!("{kind}-{:016x}", hash(input));
    let bin = d.join(format!("{base}.bin"));
    std::fs::write(&bin, input)?;
    std::fs::write(d.join(format!("{base}.txt")), text)?;
    Ok(bin)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutants_stay_within_the_length_limit() {
        let mut rng = SplitMix64::new(3);
        let mut m = Mutator {
            rng: &mut rng,
            dict: &["v ", "f "],
            max_len: 300,
        };
        let mut x = b"v 0 0 0\nf 1 2 3\n".to_vec();
        for _ in 0..10_000 {
            m.edit(&mut x, b"other 1 2\n");
            assert!(x.len() <= 300);
        }
    }

    #[test]
    fn panics_and_failures_are_crashes() {
        install_quiet_hook();
        let boom = Target {
            name: "boom",
            about: "",
            run: |b| match b.first() {
                Some(0) => panic!("zero at 3"),
                Some(1) => Verdict::Fail("bad 7".into()),
                _ => Verdict::Pass("ok".into()),
            },
            dict: &[],
            describe: None,
        };
        assert_eq!(execute(&boom, &[2]), Outcome::Pass("ok".into()));
        let p = execute(&boom, &[0]).signature().unwrap();
        assert!(
            p.starts_with("panic: panic at xtask/src/fuzz.rs:#: zero at #"),
            "{p}"
        );
        assert_eq!(execute(&boom, &[1]).signature().unwrap(), "fail: bad #");
    }
}
