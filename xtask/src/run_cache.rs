//! A run cache for long reproductions: each seeded run's result is written to
//! `target/reproduce-cache/<chapter>/<code key>/<run key>.ron` when it finishes, and read back
//! instead of recomputed by a later invocation of the same code. A chapter that takes longer
//! than one sitting (`reproduce ch4` at the thesis's sizes and seeds: hours on 2 cores) then
//! resumes where it stopped, and an interrupted run loses at most the run in progress.
//!
//! The code key is a hash of every source the runs depend on: `src/` and `Cargo.toml` of the
//! given crates and all the workspace crates they depend on, the resolved name, version and
//! source of every registry package among their dependencies (from `cargo metadata`; not dev
//! dependencies), the extra files named by the caller (the chapter's run code and shapes) and
//! a version string the caller bumps when something else its runs depend on changes. A change to any of them
//! starts an empty cache; nothing is reused across code versions. The run key names the
//! experiment (shape, method, sites, seed, options) and is chosen by the caller.
//!
//! Cached results keep the seconds measured when they ran; the chapter's page says how many
//! runs came from the cache.

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use serde::{de::DeserializeOwned, Serialize};

use crate::harness::{workspace_root, Result};

/// An open cache (or a disabled one: every lookup misses, nothing is written).
pub(crate) struct RunCache {
    dir: Option<PathBuf>,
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
            hits: 0,
            misses: 0,
        }
    }

    /// The cache of `chapter` for the current sources of `crates` (package names, with their
    /// workspace dependencies), `extra` files (relative to the workspace root) and `version`.
    pub fn open(chapter: &str, crates: &[&str], extra: &[&str], version: &str) -> Result<RunCache> {
        let root = workspace_root();
        let key = code_key(&root, crates, extra, version)?;
        let dir = root
            .join("target/reproduce-cache")
            .join(chapter)
            .join(format!("{key:016x}"));
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        Ok(RunCache {
            dir: Some(dir),
            hits: 0,
            misses: 0,
        })
    }

    /// The cache's folder, when enabled.
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    /// The cached value of `key`, or `run()`'s, written to the cache when it succeeds. A cache
    /// file that does not parse (a run killed while writing) is recomputed.
    pub fn get_or_run<T: Serialize + DeserializeOwned>(
        &mut self,
        key: &str,
        run: impl FnOnce() -> Result<T>,
    ) -> Result<T> {
        let Some(dir) = &self.dir else {
            self.misses += 1;
            return run();
        };
        let file = dir.join(format!("{}.ron", file_name(key)));
        if let Some(v) = std::fs::read_to_string(&file)
            .ok()
            .and_then(|s| ron::from_str::<T>(&s).ok())
        {
            self.hits += 1;
            eprintln!("  (from the run cache: {key})");
            return Ok(v);
        }
        let v = run()?;
        self.misses += 1;
        let text = ron::to_string(&v).map_err(|e| format!("run cache {key}: {e}"))?;
        // write then rename: a file in the cache is always complete
        let tmp = file.with_extension("ron.tmp");
        std::fs::write(&tmp, text).map_err(|e| format!("{}: {e}", tmp.display()))?;
        std::fs::rename(&tmp, &file).map_err(|e| format!("{}: {e}", file.display()))?;
        Ok(v)
    }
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
    let out = std::process::Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(["metadata", "--format-version", "1", "--offline"])
        .args(["--filter-platform", &host])
        .current_dir(root)
        .output()
        .map_err(|e| format!("run cache: cargo metadata: {e}"))?;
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
        let dir = std::env::temp_dir().join(format!("vcvt-run-cache-{}", std::process::id()));
        let mut c = RunCache {
            dir: Some(dir.clone()),
            hits: 0,
            misses: 0,
        };
        std::fs::create_dir_all(&dir).unwrap();
        let v: Vec<f64> = c
            .get_or_run("a/b c", || Ok(vec![0.1, f64::NAN, 1e-300]))
            .unwrap();
        let w: Vec<f64> = c
            .get_or_run("a/b c", || Err("must not run".into()))
            .unwrap();
        assert_eq!((c.hits, c.misses), (1, 1));
        assert_eq!(v[0].to_bits(), w[0].to_bits());
        assert!(w[1].is_nan());
        assert_eq!(v[2].to_bits(), w[2].to_bits());
        // a torn file is recomputed
        std::fs::write(dir.join("torn.ron"), "[0.1, ").unwrap();
        let t: Vec<f64> = c.get_or_run("torn", || Ok(vec![2.0])).unwrap();
        assert_eq!(t, [2.0]);
        let mut off = RunCache::disabled();
        let _: u32 = off.get_or_run("x", || Ok(1)).unwrap();
        let _: u32 = off.get_or_run("x", || Ok(1)).unwrap();
        assert_eq!((off.hits, off.misses), (0, 2));
        std::fs::remove_dir_all(&dir).ok();
    }
}
