//! A run cache for long reproductions: each seeded run's result is written when it finishes and
//! read back instead of recomputed by a later invocation of the same code. A chapter that takes
//! longer than one sitting (`reproduce ch4` at the thesis's sizes and seeds: hours on 2 cores)
//! then resumes where it stopped, and an interrupted run loses at most the run in progress.
//!
//! Two layers (decision 0024):
//!
//! - the *local* layer, `target/reproduce-cache/<chapter>/<code key>/<run key>.ron`: the whole
//!   result (sites included), on this machine only;
//! - the *kept* layer, `docs/results/<chapter>-runs/<code key>/<run key>.ron`: the result made
//!   compact by the caller (without its sites: a few kB a run), committed with the work so that a
//!   fresh checkout (a new session, another machine) resumes the chapter too. Its `pictures/`
//!   folder holds the figures drawn from those runs and, per figure, the run key it was drawn
//!   from, so that a run whose sites were not kept need not be recomputed for its picture.
//!   Its `machines.tsv` names the machine each run was computed on (`run key<TAB>machine`):
//!   the runs' seconds are that machine's.
//!
//! The code key is a hash of every source the runs depend on: `src/` and `Cargo.toml` of the
//! given crates and all the workspace crates they depend on, the resolved name, version and
//! source of every registry package among their dependencies (from `cargo metadata`; not dev
//! dependencies), the extra files named by the caller (the chapter's run code and shapes) and
//! a version string the caller bumps when something else its runs depend on changes. A change to
//! any of them starts an empty cache (the other code keys' folders are removed); nothing is
//! reused across code versions. The run key names the experiment (shape, method, sites, seed,
//! options) and is chosen by the caller.
//!
//! Cached results keep the seconds measured when they ran; the chapter's page says how many
//! runs came from the cache.

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use serde::{de::DeserializeOwned, Serialize};

use crate::harness::{workspace_root, Result};

/// An open cache (or a disabled one: every lookup misses, nothing is written).
pub(crate) struct RunCache {
    /// The local layer (whole results).
    dir: Option<PathBuf>,
    /// The kept layer (compact results and pictures).
    kept: Option<PathBuf>,
    /// This machine, as recorded beside the runs it computes.
    machine: String,
    /// The machine of each kept run (from `machines.tsv`).
    machines: HashMap<String, String>,
    /// The keys looked up, in order (each once).
    used: Vec<String>,
    /// Runs read from the cache.
    pub hits: usize,
    /// Runs computed (and written).
    pub misses: usize,
}

impl RunCache {
    /// A disabled cache (`--fresh`, `--quick`).
    pub fn disabled() -> RunCache {
        RunCache {
            dir: None,
            kept: None,
            machine: String::new(),
            machines: HashMap::new(),
            used: Vec::new(),
            hits: 0,
            misses: 0,
        }
    }

    /// The cache of `chapter` for the current sources of `crates` (package names, with their
    /// workspace dependencies), `extra` files (relative to the workspace root) and `version`.
    /// The folders of other code keys are removed from both layers. `machine` names this
    /// machine in the record of the runs it computes.
    pub fn open(
        chapter: &str,
        crates: &[&str],
        extra: &[&str],
        version: &str,
        machine: String,
    ) -> Result<RunCache> {
        let root = workspace_root();
        let key = format!("{:016x}", code_key(&root, crates, extra, version)?);
        let dir = open_layer(&root.join("target/reproduce-cache").join(chapter), &key)?;
        let kept = open_layer(&root.join(format!("docs/results/{chapter}-runs")), &key)?;
        let machines = read_machines(&kept.join(MACHINES));
        Ok(RunCache {
            dir: Some(dir),
            kept: Some(kept),
            machine,
            machines,
            used: Vec::new(),
            hits: 0,
            misses: 0,
        })
    }

    /// How many of the runs looked up so far each machine computed (`None`: not recorded).
    pub fn machines_used(&self) -> Vec<(Option<String>, usize)> {
        let mut count: Vec<(Option<String>, usize)> = Vec::new();
        for k in &self.used {
            let m = self.machines.get(k).cloned();
            match count.iter_mut().find(|(n, _)| *n == m) {
                Some((_, c)) => *c += 1,
                None => count.push((m, 1)),
            }
        }
        count
    }

    /// Records that this machine computed run `key`.
    fn record_machine(&mut self, kept: &Path, key: &str) -> Result<()> {
        use std::io::Write as _;
        let file = kept.join(MACHINES);
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&file)
            .map_err(|e| format!("{}: {e}", file.display()))?;
        writeln!(f, "{key}\t{}", self.machine).map_err(|e| format!("{}: {e}", file.display()))?;
        self.machines.insert(key.to_string(), self.machine.clone());
        Ok(())
    }

    /// The kept layer's folder, when enabled.
    pub fn kept_dir(&self) -> Option<&Path> {
        self.kept.as_deref()
    }

    /// The cached value of `key`, or `run()`'s, written to the cache when it succeeds: whole to
    /// the local layer, as `compact` makes it to the kept one. A value from the kept layer
    /// alone is the compact one. A cache file that does not parse (a run killed while writing)
    /// is recomputed.
    pub fn get_or_run<T: Serialize + DeserializeOwned>(
        &mut self,
        key: &str,
        compact: impl FnOnce(&T) -> T,
        run: impl FnOnce() -> Result<T>,
    ) -> Result<T> {
        let (Some(dir), Some(kept)) = (self.dir.clone(), self.kept.clone()) else {
            self.misses += 1;
            return run();
        };
        if !self.used.iter().any(|k| k == key) {
            self.used.push(key.to_string());
        }
        let name = format!("{}.ron", file_name(key));
        for (layer, file) in [("local", dir.join(&name)), ("kept", kept.join(&name))] {
            if let Some(v) = std::fs::read_to_string(&file)
                .ok()
                .and_then(|s| ron::from_str::<T>(&s).ok())
            {
                self.hits += 1;
                eprintln!("  (from the run cache, {layer}: {key})");
                return Ok(v);
            }
        }
        let v = run()?;
        self.misses += 1;
        write_atomic(&dir.join(&name), &v, key)?;
        write_atomic(&kept.join(&name), &compact(&v), key)?;
        self.record_machine(&kept, key)?;
        Ok(v)
    }
}

/// The kept layer's record of the machine each run was computed on.
const MACHINES: &str = "machines.tsv";

/// `run key -> machine` from a `machines.tsv` (empty when absent; the last line of a key wins).
fn read_machines(file: &Path) -> HashMap<String, String> {
    std::fs::read_to_string(file)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| l.split_once('\t'))
        .map(|(k, m)| (k.to_string(), m.to_string()))
        .collect()
}

/// `<root>/<key>`, created, with the other folders under `root` (other code keys) removed.
fn open_layer(root: &Path, key: &str) -> Result<PathBuf> {
    if let Ok(rd) = std::fs::read_dir(root) {
        for e in rd.flatten() {
            if e.path().is_dir() && e.file_name() != key {
                eprintln!(
                    "run cache: removing {} (another code key)",
                    e.path().display()
                );
                std::fs::remove_dir_all(e.path())
                    .map_err(|err| format!("{}: {err}", e.path().display()))?;
            }
        }
    }
    let dir = root.join(key);
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    Ok(dir)
}

/// Writes `v` as RON to `file` through a temporary file and a rename: a file in the cache is
/// always complete.
fn write_atomic<T: Serialize>(file: &Path, v: &T, key: &str) -> Result<()> {
    let text = ron::to_string(v).map_err(|e| format!("run cache {key}: {e}"))?;
    let tmp = file.with_extension("ron.tmp");
    std::fs::write(&tmp, text).map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, file).map_err(|e| format!("{}: {e}", file.display()))?;
    Ok(())
}

/// `key` as a file name: ASCII letters, digits, `-`, `_`, `.` kept, everything else `_`.
fn file_name(key: &str) -> String {
    key.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The FNV-1a hash of the sources (see the module documentation), stable across toolchains.
fn code_key(root: &Path, crates: &[&str], extra: &[&str], version: &str) -> Result<u64> {
    let mut h = Fnv::default();
    h.write(version.as_bytes());
    for dep in closure(root, crates)? {
        match dep {
            Dep::Local(dir) => {
                for f in files_under(&dir.join("src"))?
                    .into_iter()
                    .chain([dir.join("Cargo.toml")])
                {
                    h.file(root, &f)?;
                }
            }
            Dep::Registry(id) => h.write(id.as_bytes()),
        }
    }
    for f in extra {
        h.file(root, &root.join(f))?;
    }
    Ok(h.0)
}

/// A package the runs depend on: a workspace crate's folder, or a registry package's id (its
/// name, version and source, as resolved by `Cargo.lock`).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
enum Dep {
    Local(PathBuf),
    Registry(String),
}

/// `crates` and every package they depend on (normal and build dependencies, not dev), sorted:
/// an unrelated change to the workspace (a new crate, a dependency of another crate) keeps the
/// key.
fn closure(root: &Path, crates: &[&str]) -> Result<BTreeSet<Dep>> {
    // this platform's packages only: the others need not be downloaded
    let host = host_triple()?;
    let metadata = |offline: bool| {
        let mut c =
            std::process::Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
        c.args(["metadata", "--format-version", "1"])
            .args(["--filter-platform", &host])
            .current_dir(root);
        if offline {
            c.arg("--offline");
        }
        c.output()
            .map_err(|e| format!("run cache: cargo metadata: {e}"))
    };
    // offline first; a fresh checkout may lack some packages' sources (dev-dependencies not
    // built yet), which cargo then downloads
    let mut out = metadata(true)?;
    if !out.status.success() {
        out = metadata(false)?;
    }
    if !out.status.success() {
        return Err(format!(
            "run cache: cargo metadata failed: {}",
            String::from_utf8_lossy(&out.stderr)
        )
        .into());
    }
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    let mut pkgs: HashMap<String, Dep> = HashMap::new();
    let mut by_name: HashMap<String, String> = HashMap::new();
    for p in meta["packages"].as_array().into_iter().flatten() {
        let id = p["id"].as_str().unwrap_or_default().to_string();
        let dep = if p["source"].is_null() {
            let manifest = PathBuf::from(p["manifest_path"].as_str().unwrap_or_default());
            by_name.insert(
                p["name"].as_str().unwrap_or_default().to_string(),
                id.clone(),
            );
            Dep::Local(manifest.parent().map(Path::to_path_buf).unwrap_or_default())
        } else {
            Dep::Registry(id.clone())
        };
        pkgs.insert(id, dep);
    }
    let mut edges: HashMap<String, Vec<String>> = HashMap::new();
    for node in meta["resolve"]["nodes"].as_array().into_iter().flatten() {
        let id = node["id"].as_str().unwrap_or_default().to_string();
        let deps = node["deps"]
            .as_array()
            .into_iter()
            .flatten()
            .filter(|d| {
                d["dep_kinds"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .any(|k| k["kind"].as_str() != Some("dev"))
            })
            .filter_map(|d| d["pkg"].as_str().map(str::to_string))
            .collect();
        edges.insert(id, deps);
    }
    let mut todo = Vec::new();
    for c in crates {
        let id = by_name
            .get(*c)
            .ok_or_else(|| format!("run cache: no workspace crate {c:?}"))?;
        todo.push(id.clone());
    }
    let mut seen = BTreeSet::new();
    let mut out = BTreeSet::new();
    while let Some(id) = todo.pop() {
        if !seen.insert(id.clone()) {
            continue;
        }
        if let Some(d) = pkgs.get(&id) {
            out.insert(d.clone());
        }
        todo.extend(edges.get(&id).into_iter().flatten().cloned());
    }
    Ok(out)
}

/// The host's target triple (`rustc -vV`).
fn host_triple() -> Result<String> {
    let out = std::process::Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()))
        .arg("-vV")
        .output()
        .map_err(|e| format!("run cache: rustc -vV: {e}"))?;
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: "))
        .map(str::to_string)
        .ok_or_else(|| "run cache: no host triple in `rustc -vV`".into())
}

/// Every file under `dir`, recursively, sorted (none when `dir` is absent).
fn files_under(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd {
            let p = e?.path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// 64-bit FNV-1a.
struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
        // a separator, so that ("ab", "c") and ("a", "bc") differ
        self.0 ^= 0xff;
        self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
    }

    /// Hashes `f`'s path relative to `root` and its contents (a missing file hashes as such).
    fn file(&mut self, root: &Path, f: &Path) -> Result<()> {
        let rel = f.strip_prefix(root).unwrap_or(f);
        self.write(rel.to_string_lossy().as_bytes());
        match std::fs::read(f) {
            Ok(bytes) => self.write(&bytes),
            Err(_) => self.write(b"<missing>"),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closure_follows_workspace_dependencies() {
        let deps = closure(&workspace_root(), &["hier-cvt"]).unwrap();
        let names: Vec<String> = deps
            .iter()
            .filter_map(|d| match d {
                Dep::Local(dir) => dir.file_name().map(|n| n.to_string_lossy().into_owned()),
                Dep::Registry(_) => None,
            })
            .collect();
        for c in [
            "hier-cvt",
            "cvt-opt",
            "regularity",
            "geometry",
            "geom-predicates",
        ] {
            assert!(names.iter().any(|n| n == c), "{c} missing from {names:?}");
        }
        assert!(
            !names.iter().any(|n| n == "xtask" || n == "vcvt"),
            "{names:?}"
        );
        // registry packages come with their versions (glam is used by every crate)
        let registry = |s: &str| {
            deps.iter()
                .any(|d| matches!(d, Dep::Registry(id) if id.contains(s)))
        };
        assert!(registry("glam"));
        // dev-dependencies are not part of the key (proptest is one of regularity's)
        assert!(!registry("proptest"));
    }

    #[test]
    fn key_changes_with_the_version_and_is_stable() {
        let root = workspace_root();
        let a = code_key(&root, &["regularity"], &[], "1").unwrap();
        assert_eq!(a, code_key(&root, &["regularity"], &[], "1").unwrap());
        assert_ne!(a, code_key(&root, &["regularity"], &[], "2").unwrap());
        assert_ne!(a, code_key(&root, &["hier-cvt"], &[], "1").unwrap());
    }

    #[test]
    fn get_or_run_reads_back_what_it_wrote() {
        let base = std::env::temp_dir().join(format!("vcvt-run-cache-{}", std::process::id()));
        let dir = open_layer(&base.join("local"), "k1").unwrap();
        let kept = open_layer(&base.join("kept"), "k1").unwrap();
        let mut c = RunCache {
            dir: Some(dir.clone()),
            kept: Some(kept.clone()),
            machine: "here".into(),
            machines: HashMap::new(),
            used: Vec::new(),
            hits: 0,
            misses: 0,
        };
        let first = |v: &Vec<f64>| v[..1].to_vec();
        let v: Vec<f64> = c
            .get_or_run("a/b c", first, || Ok(vec![0.1, f64::NAN, 1e-300]))
            .unwrap();
        let w: Vec<f64> = c
            .get_or_run("a/b c", first, || Err("must not run".into()))
            .unwrap();
        assert_eq!((c.hits, c.misses), (1, 1));
        assert_eq!(v[0].to_bits(), w[0].to_bits());
        assert!(w[1].is_nan());
        assert_eq!(v[2].to_bits(), w[2].to_bits());
        // without the local layer (a fresh checkout), the kept layer gives the compact value
        std::fs::remove_dir_all(&dir).unwrap();
        std::fs::create_dir_all(&dir).unwrap();
        let k: Vec<f64> = c
            .get_or_run("a/b c", first, || Err("must not run".into()))
            .unwrap();
        assert_eq!(k.len(), 1);
        assert_eq!(k[0].to_bits(), v[0].to_bits());
        // the machine that computed it is recorded, and read back by a new cache
        assert_eq!(c.machines_used(), [(Some("here".to_string()), 1)]);
        assert_eq!(read_machines(&kept.join(MACHINES))["a/b c"], "here");
        // a torn file is recomputed
        std::fs::write(dir.join("torn.ron"), "[0.1, ").unwrap();
        let t: Vec<f64> = c.get_or_run("torn", first, || Ok(vec![2.0])).unwrap();
        assert_eq!(t, [2.0]);
        // another code key's folders go
        let other = open_layer(&base.join("kept"), "k2").unwrap();
        assert!(other.is_dir() && !kept.exists());
        let mut off = RunCache::disabled();
        let _: u32 = off.get_or_run("x", |v| *v, || Ok(1)).unwrap();
        let _: u32 = off.get_or_run("x", |v| *v, || Ok(1)).unwrap();
        assert_eq!((off.hits, off.misses), (0, 2));
        std::fs::remove_dir_all(&base).ok();
    }
}
