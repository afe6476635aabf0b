//! Skips of tests that depend on a peer program or on `../shared`, made visible and, where the
//! peer must be there, fatal.
//!
//! A test that cannot run without a peer calls [`skip_or_fail`] and returns. That
//!
//! - prints a note (`note: skipped <test> (peer <peer>): <why>`);
//! - appends one line `<peer>\t<test>\t<why>` to the skips file: `$VCVT_SKIPS_FILE`, else
//!   `$CARGO_TARGET_DIR/skips.txt`, else the workspace's `target/skips.txt` (`.ci/run` empties
//!   it before the tests and prints the count after them);
//! - panics instead when the peer is listed in `$VCVT_REQUIRE_PEERS` (comma-separated, e.g.
//!   `skimage,cgal,shared`): `.ci/run` lists there, under `CI=true`, the peers its install step
//!   provided, so that in CI a test that would skip with its peer present is a failure.
//!
//! The peers used: `skimage` (python3 with scikit-image), `cgal` (g++ with the CGAL, GMP and
//! MPFR headers), `shared` (the data set in `../shared` beside the workspace), `gltf-validator`
//! (node with the npm package `gltf-validator`, which `.ci/run` installs into `target/node`).

use std::io::Write as _;
use std::path::PathBuf;

/// The environment variable listing the peers that must not be skipped.
pub const REQUIRE_VAR: &str = "VCVT_REQUIRE_PEERS";
/// The environment variable naming the skips file.
pub const FILE_VAR: &str = "VCVT_SKIPS_FILE";

/// Is `peer` listed in `$VCVT_REQUIRE_PEERS`?
pub fn required(peer: &str) -> bool {
    std::env::var(REQUIRE_VAR)
        .map(|v| v.split(',').any(|p| p.trim() == peer))
        .unwrap_or(false)
}

/// The skips file (see the crate docs).
pub fn skips_file() -> PathBuf {
    if let Some(f) = std::env::var_os(FILE_VAR) {
        return PathBuf::from(f);
    }
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        return PathBuf::from(t).join("skips.txt");
    }
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../target/skips.txt"
    ))
}

/// The running test's name (libtest names each test's thread after it).
fn test_name() -> String {
    std::thread::current()
        .name()
        .unwrap_or("a test")
        .to_string()
}

/// Skips the calling test for want of `peer` (the caller returns next), or panics when the
/// peer is required here. `why` says what is missing.
///
/// # Panics
/// When `peer` is listed in `$VCVT_REQUIRE_PEERS`.
pub fn skip_or_fail(peer: &str, why: &str) {
    let test = test_name();
    if required(peer) {
        panic!("{test} would skip, but the peer {peer} is required here ({REQUIRE_VAR}): {why}");
    }
    println!("note: skipped {test} (peer {peer}): {why}");
    let path = skips_file();
    if let Some(dir) = path.parent() {
        let _ = std::fs::create_dir_all(dir);
    }
    let line = format!("{peer}\t{test}\t{}\n", why.replace(['\n', '\t'], " "));
    // One short append per skip: lines of concurrent tests do not interleave.
    let written = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .and_then(|mut f| f.write_all(line.as_bytes()));
    if let Err(e) = written {
        println!("note: cannot record the skip in {}: {e}", path.display());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_are_comma_separated() {
        // The variable is read as it is; an unlisted name is never required.
        assert!(!required("no-such-peer-anywhere"));
    }
}
