//! `cargo xtask reproduce <chapter>`: the thesis experiments from the RON configs of
//! `xtask/configs/`, our numbers printed beside the thesis's and written under
//! `target/reproduce/<chapter>/`.
//!
//! - `ch3`: Table 3.1 (G of polyhedra; the space-filling rows as Voronoi cells of lattices by
//!   `voronoi_clip::lattice`, the others from `regularity::polytopes`, the sphere as the limit
//!   of inscribed geodesic spheres) and the 2D optima of section 3.3 (hexagonal and square
//!   lattices by `voronoi_clip::clip2`).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use regularity::polytopes;
use serde::{Deserialize, Serialize};
use voronoi_clip::lattice::{lattice_cell, lattice_cell_2d, optimal_prism, Lattice2, Lattice3};

use crate::harness::{workspace_root, Result};

/// Chapters with experiments, and the ones still to come.
const CHAPTERS: [&str; 4] = ["ch3", "ch4", "ch5", "ch6"];
const PLANNED: [&str; 0] = [];

/// `xtask/configs/ch3.ron`.
#[derive(Debug, Deserialize)]
struct Ch3Config {
    sphere_levels: u32,
    prism_tolerance: f64,
    /// Row name to the thesis's value (printed beside ours, never used to compute).
    thesis: BTreeMap<String, f64>,
    /// The CVT experiments (Table 3.2, Figures 3.6-3.9).
    cvt: super::reproduce_ch3::Ch3Cvt,
}

/// One row of the chapter 3 table.
#[derive(Debug, Serialize)]
struct Row {
    name: &'static str,
    how: String,
    ours: f64,
    /// The closed form where one is known (derived in `voronoi-clip/tests/table_3_1.rs`).
    closed_form: Option<f64>,
    thesis: Option<f64>,
    /// Ours rounded to 7 decimals equals the thesis's value: the table reproduced.
    held: Option<bool>,
}

/// Runs the experiments of `chapter`.
pub fn reproduce(chapter: &str, quick: bool, fresh: bool, only: &[String]) -> Result<()> {
    if fresh && chapter != "ch4" {
        eprintln!("note: --fresh only matters for ch4 (the only chapter with a run cache)");
    }
    match chapter {
        "ch3" => ch3(quick),
        "ch4" => super::reproduce_ch4::ch4(quick, fresh, only),
        "ch5" => super::reproduce_ch5::ch5(quick, only),
        "ch6" => super::reproduce_ch6::ch6(quick, only),
        c if PLANNED.contains(&c) => Err(format!(
            "no experiment for {c} exists yet (implemented: {}; planned: {}); nothing was run",
            CHAPTERS.join(", "),
            PLANNED.join(", ")
        )
        .into()),
        c => Err(format!(
            "unknown chapter {c:?} (implemented: {}; planned: {})",
            CHAPTERS.join(", "),
            PLANNED.join(", ")
        )
        .into()),
    }
}

pub(crate) fn load_config<T: serde::de::DeserializeOwned>(name: &str) -> Result<(PathBuf, T)> {
    let path = workspace_root().join("xtask/configs").join(name);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let cfg = ron::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((path, cfg))
}

/// Table 3.1, the 2D optima of 3.3 and the CVT experiments; writes `ch3.md`.
fn ch3(quick: bool) -> Result<()> {
    let (cfg_path, cfg): (PathBuf, Ch3Config) = load_config("ch3.ron")?;
    let t0 = Instant::now();
    let mut rows = table_3_1_rows(&cfg)?;
    let seconds = t0.elapsed().as_secs_f64();
    rows.sort_by(|a, b| b.ours.total_cmp(&a.ours).then(a.name.cmp(b.name)));
    let mut md = String::new();
    table_3_1_md(&mut md, &rows, quick, &cfg_path, seconds)?;
    let out = workspace_root().join("target/reproduce/ch3");
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let json = serde_json::to_string_pretty(&rows)?;
    std::fs::write(out.join("table_3_1.json"), json)
        .map_err(|e| format!("{}: {e}", out.display()))?;
    let md_dir = if quick {
        workspace_root().join("target/reproduce")
    } else {
        workspace_root().join("docs/results")
    };
    let fig_dir = crate::figures::figure_dir("ch3", quick);
    let notes = super::reproduce_ch3::run(&cfg.cvt, quick, &md_dir, &fig_dir, &mut md)?;
    for n in &notes {
        writeln!(md, "\nNote: {n}")?;
    }
    writeln!(
        md,
        "\n{:.0} s in all on {}.",
        t0.elapsed().as_secs_f64(),
        super::reproduce_ch4::machine()
    )?;
    print!("{md}");
    std::fs::create_dir_all(&md_dir).map_err(|e| format!("{}: {e}", md_dir.display()))?;
    let file = md_dir.join("ch3.md");
    std::fs::write(&file, &md).map_err(|e| format!("{}: {e}", file.display()))?;
    eprintln!("wrote {}", file.display());
    for r in rows.iter().filter(|r| r.held == Some(false)) {
        eprintln!(
            "not held: {}: ours {:.10} (closed form {}), thesis {:.7}",
            r.name,
            r.ours,
            r.closed_form.map_or("none".into(), |c| format!("{c:.10}")),
            r.thesis.unwrap_or(f64::NAN)
        );
    }
    Ok(())
}

/// The closed forms of Table 3.1's G values, where one is known.
fn closed_forms() -> BTreeMap<&'static str, f64> {
    let pi = std::f64::consts::PI;
    let g2 = 5.0 / (36.0 * 3f64.sqrt());
    let (a, h_opt) = (3f64.sqrt() / 2.0, (6.0 * g2 * 3f64.sqrt()).sqrt());
    [
        ("tetrahedron", 72f64.cbrt() / 40.0),
        ("cube", 1.0 / 12.0),
        ("octahedron", 0.4 / (3.0 * (4.0f64 / 3.0).powf(5.0 / 3.0))),
        (
            "hexagonal prism",
            (2.0 * g2 * a * a * h_opt + a * h_opt.powi(3) / 12.0)
                / (3.0 * (a * h_opt).powf(5.0 / 3.0)),
        ),
        ("rhombic dodecahedron", 2f64.powf(-11.0 / 3.0)),
        ("truncated octahedron", 19.0 / (192.0 * 2f64.cbrt())),
        ("sphere", 0.2 * (3.0 / (4.0 * pi)).powf(2.0 / 3.0)),
        ("regular hexagon (2D)", g2),
        ("square (2D)", 1.0 / 12.0),
    ]
    .into_iter()
    .collect()
}

/// Table 3.1's rows: our G of each polytope beside its closed form and the thesis's value.
fn table_3_1_rows(cfg: &Ch3Config) -> Result<Vec<Row>> {
    let lattice =
        |l: Lattice3| -> Result<f64> { Ok(lattice_cell(l).map_err(|e| format!("{l:?}: {e}"))?.g) };
    let (h, prism) =
        optimal_prism(cfg.prism_tolerance).map_err(|e| format!("hexagonal prism: {e}"))?;
    let (sphere, seq) = polytopes::sphere_limit(cfg.sphere_levels);
    let hex = lattice_cell_2d(Lattice2::Hexagonal).map_err(|e| format!("hexagon: {e}"))?;
    let square = lattice_cell_2d(Lattice2::Square).map_err(|e| format!("square: {e}"))?;
    let closed = closed_forms();
    let rows = vec![
        (
            "tetrahedron",
            "regularity::polytopes (vertices (±1,±1,±1), even sign)".to_string(),
            polytopes::tetrahedron().g(),
        ),
        (
            "cube",
            "voronoi-clip: Voronoi cell of Z^3".into(),
            lattice(Lattice3::Cubic)?,
        ),
        (
            "octahedron",
            "regularity::polytopes (vertices ±e_i)".into(),
            polytopes::octahedron().g(),
        ),
        (
            "hexagonal prism",
            format!(
                "voronoi-clip: hexagonal layers at the G-minimising spacing {h:.6} (side 1/sqrt 3)"
            ),
            prism.g,
        ),
        (
            "rhombic dodecahedron",
            "voronoi-clip: Voronoi cell of FCC".into(),
            lattice(Lattice3::Fcc)?,
        ),
        (
            "truncated octahedron",
            "voronoi-clip: Voronoi cell of BCC".into(),
            lattice(Lattice3::Bcc)?,
        ),
        (
            "dodecahedron",
            "regularity::polytopes (dual of the icosahedron)".into(),
            polytopes::dodecahedron().g(),
        ),
        (
            "icosahedron",
            "regularity::polytopes (cyclic (0,±1,±φ))".into(),
            polytopes::icosahedron().g(),
        ),
        (
            "sphere",
            format!(
                "limit of geodesic spheres, levels 0..={} (level {} alone: {:.9})",
                cfg.sphere_levels,
                cfg.sphere_levels,
                seq.last().copied().unwrap_or(f64::NAN)
            ),
            sphere,
        ),
        (
            "regular hexagon (2D)",
            "voronoi-clip: Voronoi cell of the hexagonal lattice".into(),
            hex.g,
        ),
        (
            "square (2D)",
            "voronoi-clip: Voronoi cell of Z^2 (the thesis prints no value for the square; \
             1/12 in its Table 3.1 is the cube's)"
                .into(),
            square.g,
        ),
    ]
    .into_iter()
    .map(|(name, how, ours)| {
        let thesis = cfg.thesis.get(name).copied();
        Row {
            name,
            how,
            ours,
            closed_form: closed.get(name).copied(),
            thesis,
            held: thesis.map(|t| format!("{ours:.7}") == format!("{t:.7}")),
        }
    })
    .collect::<Vec<_>>();
    Ok(rows)
}

/// Table 3.1 in markdown, with the chapter's title.
fn table_3_1_md(
    md: &mut String,
    rows: &[Row],
    quick: bool,
    cfg_path: &Path,
    seconds: f64,
) -> Result<()> {
    writeln!(
        md,
        "# Thesis chapter 3, reproduced{}",
        if quick { " (--quick)" } else { "" }
    )?;
    writeln!(md)?;
    writeln!(
        md,
        "`cargo xtask reproduce ch3{}` (config `{}`). Table 3.1 and the 2D optima of 3.3: {seconds:.2} s.",
        if quick { " --quick" } else { "" },
        cfg_path
            .strip_prefix(workspace_root())
            .unwrap_or(cfg_path)
            .display()
    )?;
    writeln!(
        md,
        "`held`: our value rounded to 7 decimals is the thesis's value. `closed form`: derived \
         independently (see `crates/voronoi-clip/tests/table_3_1.rs`); `—` where none is used."
    )?;
    writeln!(md)?;
    writeln!(
        md,
        "| polytope | G ours | closed form | G thesis | ours - thesis | held | computed as |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|")?;
    for r in rows {
        let (t, d, held) = match r.thesis {
            Some(t) => (
                format!("{t:.7}"),
                format!("{:+.1e}", r.ours - t),
                if r.held == Some(true) {
                    "held"
                } else {
                    "not held"
                },
            ),
            None => ("—".into(), "—".into(), "—"),
        };
        let cf = r
            .closed_form
            .map_or("—".to_string(), |c| format!("{c:.10}"));
        writeln!(
            md,
            "| {} | {:.10} | {cf} | {t} | {d} | {held} | {} |",
            r.name, r.ours, r.how
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ch3_config_parses_and_names_every_row() {
        let (_, cfg): (PathBuf, Ch3Config) = load_config("ch3.ron").unwrap();
        assert!(cfg.sphere_levels >= 2 && cfg.prism_tolerance > 0.0);
        for name in [
            "tetrahedron",
            "cube",
            "octahedron",
            "hexagonal prism",
            "rhombic dodecahedron",
            "truncated octahedron",
            "dodecahedron",
            "icosahedron",
            "sphere",
            "regular hexagon (2D)",
        ] {
            assert!(cfg.thesis.contains_key(name), "{name}");
        }
        // the thesis prints G for the cube only, not for the square (issue 21, item 6)
        assert!(!cfg.thesis.contains_key("square (2D)"));
        assert!(reproduce("ch9", false, false, &[]).is_err());
    }
}
