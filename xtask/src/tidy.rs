//! `cargo xtask tidy`: house rules that `cargo fmt` and `cargo clippy` do not check.
//!
//! 1. **Layering** (fails on a violation). The order of the workspace crates is declared in
//!    `docs/architecture.md`, section `## Layers`, as a fenced block tagged `layers`: one level
//!    per line, lowest first, the crates of a level separated by spaces or commas (`#` starts a
//!    comment). A crate may depend only on crates on a strictly lower level; two crates on one
//!    level may not depend on each other. The rule is the same for normal, build and dev
//!    dependencies: a test that needs a crate above or beside its own belongs to the higher
//!    crate (and `cargo tree`, which shows dev-dependencies, then shows the layering as it is).
//!    The edges are read from `cargo metadata --format-version 1 --no-deps`. A workspace crate
//!    missing from the list fails; a listed crate that is not (yet) in the workspace is noted.
//! 2. **Function length** (warns; `--strict-length` fails on a function over the limit that is
//!    not in the allow-list `xtask/tidy-long-functions.txt`). No function may be longer than
//!    [`MAX_FN_LINES`] lines (from its `fn` line to its closing brace) in `crates/*/src`,
//!    `xtask/src` and `fuzz/src`; `#[cfg(test)]` items, `tests/` and `benches/` are not
//!    scanned, nor files marked `@generated` in their first lines. The scanner is a brace
//!    matcher over the text with comments, strings and char literals blanked, not a parser:
//!    a function is a `{` block whose item header (the text since the previous `{`, `}` or a
//!    `;` outside brackets) holds `fn NAME`; its name is qualified by the enclosing
//!    `impl`/`trait`/`mod` blocks (`Ctx::cell`). Macros that generate functions are not seen,
//!    and a `fn NAME` inside a macro body counts as a function.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::harness::{workspace_root, Result};

/// The longest function allowed outside tests and generated tables, in lines.
pub const MAX_FN_LINES: usize = 150;

/// Where the long functions still to split are listed (`PATH NAME`, one a line).
const ALLOW_LIST: &str = "xtask/tidy-long-functions.txt";

/// Options of `cargo xtask tidy`.
#[derive(Debug, Clone, clap::Args)]
pub struct TidyArgs {
    /// Fail (not only warn) on a function over the limit that is not in the allow-list.
    #[arg(long)]
    pub strict_length: bool,
}

/// Runs every check; fails when the layering is violated (or, with `--strict-length`, on a
/// long function not allow-listed).
pub fn tidy(args: &TidyArgs) -> Result<()> {
    let root = workspace_root();
    let arch = root.join("docs/architecture.md");
    let text = std::fs::read_to_string(&arch).map_err(|e| format!("{}: {e}", arch.display()))?;
    let levels = parse_layers(&text).map_err(|e| format!("{}: {e}", arch.display()))?;
    let metadata = cargo_metadata(&root)?;
    let graph = workspace_graph(&metadata, &root)?;
    println!("tidy: layering (docs/architecture.md `## Layers`, cargo metadata)");
    let layering = check_layers(&levels, &graph);
    for n in &layering.notes {
        println!("note: {n}");
    }
    for e in &layering.errors {
        println!("error: {e}");
    }
    println!(
        "layering: {} crates, {} workspace edges, {} violation(s)",
        graph.crates.len(),
        graph.edges.len(),
        layering.errors.len()
    );

    println!("\ntidy: function length (at most {MAX_FN_LINES} lines outside tests)");
    let allow = read_allow_list(&root)?;
    let long = long_functions(&root)?;
    let length = judge_lengths(&long, &allow);
    for l in &length.lines {
        println!("{l}");
    }
    println!(
        "function length: {} over {MAX_FN_LINES} lines ({} allow-listed, {} not)",
        long.len(),
        long.len() - length.unlisted,
        length.unlisted
    );

    let mut failed = Vec::new();
    if !layering.errors.is_empty() {
        failed.push(format!("{} layering violation(s)", layering.errors.len()));
    }
    if args.strict_length && length.unlisted > 0 {
        failed.push(format!(
            "{} function(s) over {MAX_FN_LINES} lines not in {ALLOW_LIST}",
            length.unlisted
        ));
    }
    if failed.is_empty() {
        println!("\ntidy: ok");
        Ok(())
    } else {
        Err(format!("tidy failed: {}", failed.join("; ")).into())
    }
}

// ---------------------------------------------------------------------------------------------
// layering

/// The levels of `## Layers`' fenced `layers` block, lowest first.
pub fn parse_layers(markdown: &str) -> std::result::Result<Vec<Vec<String>>, String> {
    let mut lines = markdown.lines();
    lines
        .by_ref()
        .find(|l| l.trim_end() == "## Layers")
        .ok_or("no `## Layers` section")?;
    let mut in_block = false;
    let mut levels = Vec::new();
    for l in lines {
        let t = l.trim();
        if !in_block {
            if t.starts_with("## ") {
                break;
            }
            if t.starts_with("```") && t[3..].trim() == "layers" {
                in_block = true;
            }
            continue;
        }
        if t.starts_with("```") {
            return if levels.is_empty() {
                Err("the `layers` block lists no level".into())
            } else {
                Ok(levels)
            };
        }
        let body = t.split('#').next().unwrap_or("");
        let crates: Vec<String> = body
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|w| !w.is_empty())
            .map(str::to_string)
            .collect();
        if !crates.is_empty() {
            levels.push(crates);
        }
    }
    Err(if in_block {
        "the `layers` block is not closed".into()
    } else {
        "no ```layers block in `## Layers`".into()
    })
}

/// The kind of a dependency edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DepKind {
    /// `[dependencies]`.
    Normal,
    /// `[build-dependencies]`.
    Build,
    /// `[dev-dependencies]`.
    Dev,
}

/// One dependency of a workspace crate on another.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Edge {
    /// The dependent crate.
    pub from: String,
    /// The crate depended on.
    pub to: String,
    /// Normal, build or dev.
    pub kind: DepKind,
}

/// The workspace crates (name, manifest relative to the root) and the edges between them.
#[derive(Debug, Default)]
pub struct Graph {
    /// Package name to its manifest path.
    pub crates: BTreeMap<String, String>,
    /// Dependencies of workspace crates on workspace crates.
    pub edges: Vec<Edge>,
}

fn cargo_metadata(root: &Path) -> Result<Value> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--no-deps"])
        .current_dir(root)
        .output()?;
    if !out.status.success() {
        return Err(format!(
            "cargo metadata failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        )
        .into());
    }
    Ok(serde_json::from_slice(&out.stdout)?)
}

/// The workspace graph of `cargo metadata --no-deps` output (whose `packages` are the
/// workspace members).
pub fn workspace_graph(metadata: &Value, root: &Path) -> Result<Graph> {
    let packages = metadata["packages"]
        .as_array()
        .ok_or("cargo metadata: no `packages` array")?;
    let mut g = Graph::default();
    for p in packages {
        let name = p["name"]
            .as_str()
            .ok_or("cargo metadata: a package without name")?;
        let manifest = p["manifest_path"].as_str().unwrap_or("");
        let rel = Path::new(manifest)
            .strip_prefix(root)
            .map_or(manifest.to_string(), |r| r.display().to_string());
        g.crates.insert(name.to_string(), rel);
    }
    for p in packages {
        let from = p["name"].as_str().unwrap_or_default();
        for d in p["dependencies"].as_array().into_iter().flatten() {
            let to = d["name"].as_str().unwrap_or_default();
            if !g.crates.contains_key(to) {
                continue;
            }
            let kind = match d["kind"].as_str() {
                Some("dev") => DepKind::Dev,
                Some("build") => DepKind::Build,
                _ => DepKind::Normal,
            };
            let e = Edge {
                from: from.to_string(),
                to: to.to_string(),
                kind,
            };
            // a crate may list the same dependency twice (e.g. per target)
            if !g.edges.contains(&e) {
                g.edges.push(e);
            }
        }
    }
    Ok(g)
}

/// What the layering check found.
#[derive(Debug, Default)]
pub struct LayerReport {
    /// Violations, one sentence each.
    pub errors: Vec<String>,
    /// Listed crates that are not workspace crates.
    pub notes: Vec<String>,
}

/// Checks every edge of `graph` against `levels` (lowest first).
pub fn check_layers(levels: &[Vec<String>], graph: &Graph) -> LayerReport {
    let mut r = LayerReport::default();
    let mut level: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, l) in levels.iter().enumerate() {
        for c in l {
            if let Some(j) = level.insert(c, i) {
                r.errors.push(format!(
                    "{c} is listed twice in `## Layers` (levels {j} and {i})"
                ));
            }
        }
    }
    for (c, l) in &level {
        if !graph.crates.contains_key(*c) {
            r.notes.push(format!(
                "{c} (level {l}) is listed but is not a workspace crate (not created yet?)"
            ));
        }
    }
    for (c, manifest) in &graph.crates {
        if !level.contains_key(c.as_str()) {
            r.errors.push(format!(
                "{c} ({manifest}) is a workspace crate missing from docs/architecture.md `## Layers`"
            ));
        }
    }
    for e in &graph.edges {
        let (Some(&a), Some(&b)) = (level.get(e.from.as_str()), level.get(e.to.as_str())) else {
            continue;
        };
        if b >= a {
            let kind = match e.kind {
                DepKind::Normal => "",
                DepKind::Build => " (build-dependency)",
                DepKind::Dev => " (dev-dependency)",
            };
            let how = if a == b {
                "on the same level"
            } else {
                "above it"
            };
            r.errors.push(format!(
                "{} (level {a}) depends on {} (level {b}){kind}, not below it: {how}",
                e.from, e.to
            ));
        }
    }
    r
}

// ---------------------------------------------------------------------------------------------
// function length

/// A function over the limit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LongFn {
    /// The file, relative to the workspace root (`/`-separated).
    pub path: String,
    /// Qualified by the enclosing `impl`, `trait` and `mod` blocks, e.g. `Ctx::cell`.
    pub name: String,
    /// The line of `fn` (1-based).
    pub line: usize,
    /// Lines from `fn` to the closing brace.
    pub lines: usize,
}

/// The printed verdicts of the length check.
struct LengthReport {
    lines: Vec<String>,
    /// Offenders not in the allow-list.
    unlisted: usize,
}

fn judge_lengths(long: &[LongFn], allow: &BTreeSet<(String, String)>) -> LengthReport {
    let mut lines = Vec::new();
    let mut unlisted = 0;
    for f in long {
        let listed = allow.contains(&(f.path.clone(), f.name.clone()));
        unlisted += usize::from(!listed);
        lines.push(format!(
            "warning: {}:{}: fn {} is {} lines (limit {MAX_FN_LINES}){}",
            f.path,
            f.line,
            f.name,
            f.lines,
            if listed {
                ", allow-listed until split"
            } else {
                ", NOT in the allow-list"
            }
        ));
    }
    for (p, n) in allow {
        if !long.iter().any(|f| &f.path == p && &f.name == n) {
            lines.push(format!(
                "note: {ALLOW_LIST}: `{p} {n}` is no longer over the limit (or gone): remove it"
            ));
        }
    }
    LengthReport { lines, unlisted }
}

fn read_allow_list(root: &Path) -> Result<BTreeSet<(String, String)>> {
    let path = root.join(ALLOW_LIST);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(format!("{}: {e}", path.display()).into()),
    };
    Ok(parse_allow_list(&text))
}

/// `PATH NAME` pairs, one a line; `#` starts a comment.
pub fn parse_allow_list(text: &str) -> BTreeSet<(String, String)> {
    text.lines()
        .filter_map(|l| {
            let mut w = l.split('#').next().unwrap_or("").split_whitespace();
            Some((w.next()?.to_string(), w.next()?.to_string()))
        })
        .collect()
}

/// The `.rs` files under `crates/*/src`, `xtask/src` and `fuzz/src`.
fn source_files(root: &Path) -> Result<Vec<PathBuf>> {
    let mut dirs = vec![root.join("xtask/src"), root.join("fuzz/src")];
    for e in std::fs::read_dir(root.join("crates"))? {
        dirs.push(e?.path().join("src"));
    }
    let mut files = Vec::new();
    while let Some(d) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let p = e?.path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
    files.sort();
    Ok(files)
}

/// Every function over [`MAX_FN_LINES`] lines in the scanned sources, longest first.
pub fn long_functions(root: &Path) -> Result<Vec<LongFn>> {
    let mut out = Vec::new();
    for f in source_files(root)? {
        let text = std::fs::read_to_string(&f)?;
        if text.lines().take(5).any(|l| l.contains("@generated")) {
            continue;
        }
        let rel = f
            .strip_prefix(root)
            .unwrap_or(&f)
            .to_string_lossy()
            .replace('\\', "/");
        for (name, line, lines) in functions(&text) {
            if lines > MAX_FN_LINES {
                out.push(LongFn {
                    path: rel.clone(),
                    name,
                    line,
                    lines,
                });
            }
        }
    }
    out.sort_by(|a, b| b.lines.cmp(&a.lines).then(a.path.cmp(&b.path)));
    Ok(out)
}

/// `src` with comments, string and char literals replaced by spaces (newlines kept).
pub fn blank(src: &str) -> Vec<char> {
    let c: Vec<char> = src.chars().collect();
    let mut out = c.clone();
    let n = c.len();
    let ident = |k: usize| k < n && (c[k].is_alphanumeric() || c[k] == '_');
    let wipe = |a: usize, b: usize, out: &mut Vec<char>| {
        for x in out.iter_mut().take(b.min(n)).skip(a) {
            if *x != '\n' {
                *x = ' ';
            }
        }
    };
    let mut i = 0;
    while i < n {
        let prev_ident = i > 0 && ident(i - 1);
        if c[i] == '/' && i + 1 < n && c[i + 1] == '/' {
            let e = (i..n).find(|&k| c[k] == '\n').unwrap_or(n);
            wipe(i, e, &mut out);
            i = e;
        } else if c[i] == '/' && i + 1 < n && c[i + 1] == '*' {
            let (mut depth, mut k) = (1, i + 2);
            while k < n && depth > 0 {
                if c[k] == '/' && k + 1 < n && c[k + 1] == '*' {
                    depth += 1;
                    k += 2;
                } else if c[k] == '*' && k + 1 < n && c[k + 1] == '/' {
                    depth -= 1;
                    k += 2;
                } else {
                    k += 1;
                }
            }
            wipe(i, k, &mut out);
            i = k;
        } else if !prev_ident && (c[i] == 'r' || (c[i] == 'b' && i + 1 < n && c[i + 1] == 'r')) {
            // raw string r"..", r#".."#, br#".."#
            let s = if c[i] == 'b' { i + 2 } else { i + 1 };
            let hashes = (s..n).take_while(|&k| c[k] == '#').count();
            if s + hashes < n && c[s + hashes] == '"' {
                let mut k = s + hashes + 1;
                while k < n && !(c[k] == '"' && (1..=hashes).all(|h| k + h < n && c[k + h] == '#'))
                {
                    k += 1;
                }
                let e = (k + 1 + hashes).min(n);
                wipe(i, e, &mut out);
                i = e;
            } else {
                i += 1;
            }
        } else if c[i] == '"' {
            let mut k = i + 1;
            while k < n && c[k] != '"' {
                k += if c[k] == '\\' { 2 } else { 1 };
            }
            wipe(i, k + 1, &mut out);
            i = k + 1;
        } else if c[i] == '\'' {
            // a char literal ('x', '\n', '\u{..}'), else a lifetime or label
            if i + 1 < n && c[i + 1] == '\\' {
                let k = (i + 3..n).find(|&k| c[k] == '\'').unwrap_or(n);
                wipe(i, k + 1, &mut out);
                i = k + 1;
            } else if i + 2 < n && c[i + 2] == '\'' {
                wipe(i, i + 3, &mut out);
                i += 3;
            } else {
                i += 1;
            }
        } else {
            i += 1;
        }
    }
    out
}

/// What a `{` opens.
enum Block {
    /// A function, with its qualified name and `fn` line.
    Fn(String, usize),
    /// An `impl`, `trait` or `mod` block naming what it holds.
    Scope(String),
    /// Anything else (an expression block, a struct body, a match).
    Plain,
    /// A `#[cfg(test)]` item: nothing inside is counted.
    Test,
}

/// `(qualified name, fn line, lines)` of every function with a body in `src`, outside
/// `#[cfg(test)]` items.
pub fn functions(src: &str) -> Vec<(String, usize, usize)> {
    let c = blank(src);
    let mut line_of = Vec::with_capacity(c.len() + 1);
    let mut line = 1;
    for &ch in &c {
        line_of.push(line);
        if ch == '\n' {
            line += 1;
        }
    }
    let mut stack: Vec<Block> = Vec::new();
    let mut out = Vec::new();
    let mut header_start = 0;
    // `(`/`[` depth: a `;` inside them (`[u32; 3]`) does not end an item header
    let mut nesting = 0usize;
    for (i, &ch) in c.iter().enumerate() {
        match ch {
            '(' | '[' => nesting += 1,
            ')' | ']' => nesting = nesting.saturating_sub(1),
            '{' => {
                let header: String = c[header_start..i].iter().collect();
                let in_test = stack.iter().any(|b| matches!(b, Block::Test));
                let block = if in_test || header.contains("cfg(test)") {
                    Block::Test
                } else if let Some((name, off)) = fn_name(&header) {
                    let scope: Vec<&str> = stack
                        .iter()
                        .filter_map(|b| match b {
                            Block::Scope(s) => Some(s.as_str()),
                            Block::Fn(..) | Block::Plain | Block::Test => None,
                        })
                        .collect();
                    let q = if scope.is_empty() {
                        name
                    } else {
                        format!("{}::{name}", scope.join("::"))
                    };
                    let at = header_start + header[..off].chars().count();
                    Block::Fn(q, line_of[at])
                } else if let Some(s) = scope_name(&header) {
                    Block::Scope(s)
                } else {
                    Block::Plain
                };
                stack.push(block);
                header_start = i + 1;
            }
            '}' => {
                if let Some(Block::Fn(name, start)) = stack.pop() {
                    out.push((name, start, line_of[i] - start + 1));
                }
                header_start = i + 1;
            }
            ';' if nesting == 0 => header_start = i + 1,
            _ => {}
        }
    }
    out
}

/// The identifiers of `s`, with their byte offsets.
fn words(s: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, ch) in s.char_indices() {
        let w = ch.is_alphanumeric() || ch == '_';
        match (w, start) {
            (true, None) => start = Some(i),
            (false, Some(a)) => {
                out.push((a, &s[a..i]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(a) = start {
        out.push((a, &s[a..]));
    }
    out
}

/// `fn NAME` in an item header: the name and the byte offset of `fn`. A `fn` pointer type
/// (`fn(`) has no name and does not count.
fn fn_name(header: &str) -> Option<(String, usize)> {
    let w = words(header);
    w.iter().enumerate().find_map(|(k, &(off, word))| {
        let (next_off, next) = *w.get(k + 1)?;
        let between = &header[off + 2..next_off];
        (word == "fn" && between.trim().is_empty() && !next.starts_with(char::is_numeric))
            .then(|| (next.to_string(), off))
    })
}

/// The name an `impl`, `trait` or `mod` header gives its block (`impl<T> Foo<T> for Bar` ->
/// `Bar`).
fn scope_name(header: &str) -> Option<String> {
    let w = words(header);
    let (k, &(off, kw)) = w
        .iter()
        .enumerate()
        .find(|(_, (_, x))| matches!(*x, "impl" | "trait" | "mod"))?;
    if kw != "impl" {
        return w.get(k + 1).map(|x| x.1.to_string());
    }
    // the type: after ` for ` if any, else after the generics; its last path segment
    let rest = &header[off + 4..];
    let rest = rest.trim_start();
    let rest = if rest.starts_with('<') {
        let mut depth = 0;
        let end = rest
            .char_indices()
            .find(|&(_, ch)| {
                match ch {
                    '<' => depth += 1,
                    '>' => depth -= 1,
                    _ => {}
                }
                depth == 0
            })
            .map_or(rest.len(), |(i, _)| i + 1);
        &rest[end..]
    } else {
        rest
    };
    let ty = words(rest)
        .iter()
        .position(|&(_, x)| x == "for")
        .map_or(rest, |p| &rest[words(rest)[p].0 + 3..]);
    let ty = ty.split(['<', '{']).next().unwrap_or(ty);
    let ty = ty.split(" where").next().unwrap_or(ty);
    ty.rsplit("::")
        .next()
        .map(|s| s.trim().trim_start_matches('&').trim().to_string())
        .filter(|s| !s.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    const ARCH: &str = "# Architecture\n\n## Layers\n\nLowest first.\n\n```layers\n\
        low-a, low-b   # level 0\nmid\n\ntop another-missing\n```\n\n## Next\n";

    fn metadata(edges: &[(&str, &str, Option<&str>)]) -> Value {
        let names = ["low-a", "low-b", "mid", "top", "stray"];
        let packages: Vec<Value> = names
            .iter()
            .map(|n| {
                let deps: Vec<Value> = edges
                    .iter()
                    .filter(|e| e.0 == *n)
                    .map(|e| serde_json::json!({"name": e.1, "kind": e.2, "path": "/w/x"}))
                    .chain([serde_json::json!({"name": "serde", "kind": null})])
                    .collect();
                serde_json::json!({
                    "name": n,
                    "manifest_path": format!("/w/crates/{n}/Cargo.toml"),
                    "dependencies": deps,
                })
            })
            .collect();
        serde_json::json!({ "packages": packages })
    }

    #[test]
    fn layers_parse_from_the_fenced_block() {
        let l = parse_layers(ARCH).unwrap();
        assert_eq!(
            l,
            [
                vec!["low-a", "low-b"],
                vec!["mid"],
                vec!["top", "another-missing"]
            ]
        );
        assert!(parse_layers("## Layers\n\nno block\n## Other\n```layers\na\n```").is_err());
        assert!(parse_layers("## Layers\n```layers\na\n").is_err());
    }

    #[test]
    fn the_layering_check_reports_each_wrong_edge() {
        let levels = parse_layers(ARCH).unwrap();
        let good = [
            ("mid", "low-a", None),
            ("top", "mid", Some("dev")),
            ("top", "low-b", Some("build")),
        ];
        let g = workspace_graph(&metadata(&good), Path::new("/w")).unwrap();
        assert_eq!(g.edges.len(), 3, "serde is not a workspace crate");
        let r = check_layers(&levels, &g);
        // `stray` is in the workspace but not listed; `another-missing` is listed only
        assert_eq!(
            r.errors,
            ["stray (crates/stray/Cargo.toml) is a workspace crate missing from docs/architecture.md `## Layers`"]
        );
        assert_eq!(r.notes.len(), 1);
        assert!(r.notes[0].starts_with("another-missing (level 2)"));

        // the deliberately wrong edges: sideways, up, and a dev-dependency up
        let bad = [
            ("low-a", "low-b", None),
            ("mid", "top", None),
            ("low-b", "mid", Some("dev")),
            ("mid", "low-a", None),
        ];
        let g = workspace_graph(&metadata(&bad), Path::new("/w")).unwrap();
        let r = check_layers(&levels, &g);
        let wrong: Vec<&String> = r.errors.iter().filter(|e| e.contains("depends")).collect();
        assert_eq!(
            wrong,
            [
                "low-a (level 0) depends on low-b (level 0), not below it: on the same level",
                "low-b (level 0) depends on mid (level 1) (dev-dependency), not below it: above it",
                "mid (level 1) depends on top (level 2), not below it: above it",
            ]
        );
    }

    #[test]
    fn the_architecture_page_declares_the_layers() {
        let text = std::fs::read_to_string(workspace_root().join("docs/architecture.md")).unwrap();
        let levels = parse_layers(&text).unwrap();
        assert!(levels.len() >= 2, "{levels:?}");
        for c in [
            "geom-predicates",
            "delaunay3",
            "voronoi-clip",
            "cvt-opt",
            "xtask",
        ] {
            assert!(levels.iter().flatten().any(|x| x == c), "{c} not listed");
        }
    }

    #[test]
    fn a_crate_listed_twice_is_an_error() {
        let levels = parse_layers("## Layers\n```layers\na\nb a\n```\n").unwrap();
        let r = check_layers(&levels, &Graph::default());
        assert!(r.errors[0].contains("a is listed twice"), "{:?}", r.errors);
    }

    #[test]
    fn the_scanner_skips_literals_comments_and_tests() {
        let long_body = "    let x = 1;\n".repeat(3);
        let src = format!(
            "struct S {{ f: fn(u32) }}\n\
             impl<T: Clone> Tr<T> for Ctx<'_, T> {{\n    fn cell(&self) -> char {{\n{long_body}        \
             let s = \"}}}}\"; let r = r#\"{{\"#; let c = '{{'; let d = '\\'';\n        \
             // }} }}\n        /* {{ /* }} */ */\n        let _: &'static str = \"\";\n        'x'\n    }}\n}}\n\
             mod m {{\n    pub fn free() {{\n        if true {{ }}\n    }}\n}}\n\
             trait Q {{ fn decl(&self); fn def(&self, _: [u8; 2]) {{}} }}\n\
             #[cfg(test)]\nmod tests {{\n    fn hidden() {{}}\n}}\n\
             fn last() {{}}\n"
        );
        let f = functions(&src);
        let names: Vec<&str> = f.iter().map(|x| x.0.as_str()).collect();
        assert_eq!(names, ["Ctx::cell", "m::free", "Q::def", "last"]);
        // Ctx::cell: from its `fn` line (3) to its closing brace (12)
        assert_eq!((f[0].1, f[0].2), (3, 10));
        assert_eq!((f[1].1, f[1].2), (15, 3));
    }

    #[test]
    fn lengths_are_judged_against_the_allow_list() {
        let long = [
            LongFn {
                path: "a.rs".into(),
                name: "f".into(),
                line: 1,
                lines: 200,
            },
            LongFn {
                path: "b.rs".into(),
                name: "S::g".into(),
                line: 9,
                lines: 151,
            },
        ];
        let allow = parse_allow_list("# comment\na.rs f  # 200 lines\ngone.rs h\n");
        let r = judge_lengths(&long, &allow);
        assert_eq!(r.unlisted, 1);
        assert!(r.lines[0].ends_with("allow-listed until split"));
        assert!(r.lines[1].contains("b.rs:9: fn S::g is 151 lines") && r.lines[1].contains("NOT"));
        assert!(r.lines[2].contains("`gone.rs h` is no longer over the limit"));
    }
}
