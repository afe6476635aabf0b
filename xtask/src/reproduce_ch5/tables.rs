//! The markdown tables: every measure of a data set, the thesis's Tables 5.1-5.4.

use std::fmt::Write as _;
use std::path::Path;

use super::config::ThesisRow;
use super::figures::ranking;
use super::rows::{Dataset, METHODS};
use super::stats::ranks;
use crate::harness::Result;

pub(super) fn dash() -> String {
    "–".to_string()
}

pub(super) fn q4(q: Option<[f64; 4]>) -> [String; 4] {
    match q {
        Some(q) => [
            format!("{:.2}", q[0]),
            format!("{:.2}", q[1]),
            format!("{:.3}", q[2]),
            format!("{:.3}", q[3]),
        ],
        None => [dash(), dash(), dash(), dash()],
    }
}

/// A data set's full table (every measure of every method).
pub(super) fn full_table(md: &mut String, d: &Dataset) -> Result<()> {
    writeln!(
        md,
        "| method | size | Dmean | Drmse | Nmean | Nrmse | Gmax | Gmean | VQ1 | VQ2 | VQ3 | VQ4 | SQ1 | SQ2 | SQ3 | SQ4 | manifold (χ) | seconds |"
    )?;
    writeln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )?;
    for r in &d.rows {
        if let Some(why) = &r.failed {
            writeln!(md, "| {} | {why} |||||||||||||||||", r.method)?;
            continue;
        }
        let a = r.acc;
        let [v1, v2, v3, v4] = q4(r.vq);
        let [s1, s2, s3, s4] = q4(r.sq);
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {v1} | {v2} | {v3} | {v4} | {s1} | {s2} | {s3} | {s4} | {} | {:.3} |",
            r.method,
            r.size,
            a.map_or(dash(), |a| format!("{:.4}", a.d_mean * 100.0)),
            a.map_or(dash(), |a| format!("{:.4}", a.d_rmse * 100.0)),
            a.map_or(dash(), |a| format!("{:.3}", a.n_mean)),
            a.map_or(dash(), |a| format!("{:.3}", a.n_rmse)),
            r.g.map_or(dash(), |g| format!("{:.3}", g.0 * 100.0)),
            r.g.map_or(dash(), |g| format!("{:.3}", g.1 * 100.0)),
            r.manifold.map_or(dash(), |(ok, chi)| format!(
                "{} ({chi})",
                if ok { "yes" } else { "no" }
            )),
            r.seconds
        )?;
    }
    Ok(())
}

pub(super) fn thesis_tables(
    md: &mut String,
    ours: &[&Dataset],
    thesis: &[ThesisRow],
) -> Result<()> {
    let f2 = |x: f64| format!("{x:.2}");
    // Table 5.1
    writeln!(md, "\n### Table 5.1: accuracy and regularity (Dmean, Drmse, Gmax, Gmean ×1e-2)\n\nOur D are in units of the data set scaled to a largest box side of 2; the thesis does not give its scale, so only the order of the methods within a data set compares.\n")?;
    writeln!(
        md,
        "| data set (sites) | method | Dmean | Drmse | Nmean | Nrmse | Gmax | Gmean |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    for d in ours {
        for r in &d.rows {
            let a = r.acc;
            writeln!(
                md,
                "| ours: {} ({}) | {} | {} | {} | {} | {} | {} | {} |",
                d.name,
                d.sites,
                r.method,
                a.map_or(dash(), |a| format!("{:.3}", a.d_mean * 100.0)),
                a.map_or(dash(), |a| format!("{:.3}", a.d_rmse * 100.0)),
                a.map_or(dash(), |a| f2(a.n_mean)),
                a.map_or(dash(), |a| f2(a.n_rmse)),
                r.g.map_or(dash(), |g| f2(g.0 * 100.0)),
                r.g.map_or(dash(), |g| f2(g.1 * 100.0)),
            )?;
        }
    }
    for t in thesis.iter().filter(|t| t.acc.is_some() || t.g.is_some()) {
        let a = t.acc;
        writeln!(
            md,
            "| thesis: {} | {} | {} | {} | {} | {} | {} | {} |",
            t.dataset,
            t.method,
            a.map_or(dash(), |a| f2(a.0)),
            a.map_or(dash(), |a| f2(a.1)),
            a.map_or(dash(), |a| f2(a.2)),
            a.map_or(dash(), |a| f2(a.3)),
            t.g.map_or(dash(), |g| f2(g.0)),
            t.g.map_or(dash(), |g| f2(g.1)),
        )?;
    }
    // Tables 5.2 and 5.3
    for (title, col, pick) in [
        (
            "Table 5.2: mean tetrahedron quality (CGAL's tetrahedra; the CVT's dual tetrahedralisation)",
            "VQ",
            0usize,
        ),
        (
            "Table 5.3: mean boundary triangle quality",
            "SQ",
            1,
        ),
    ] {
        writeln!(md, "\n### {title}\n")?;
        writeln!(
            md,
            "| data set | method | {col}1 | {col}2 | {col}3 | {col}4 |"
        )?;
        writeln!(md, "|---|---|---|---|---|---|")?;
        for d in ours {
            for r in d
                .rows
                .iter()
                .filter(|r| r.method == "CGAL (10 it.)" || r.method == "CVT1 (10 it.)")
            {
                let [a, b, c, e] = q4(if pick == 0 { r.vq } else { r.sq });
                writeln!(
                    md,
                    "| ours: {} | {} | {a} | {b} | {c} | {e} |",
                    d.name, r.method
                )?;
            }
        }
        for t in thesis {
            if let Some(q) = if pick == 0 { t.vq } else { t.sq } {
                writeln!(
                    md,
                    "| thesis: {} | {} | {:.2} | {:.2} | {:.2} | {:.2} |",
                    t.dataset, t.method, q.0, q.1, q.2, q.3
                )?;
            }
        }
    }
    // Table 5.4
    writeln!(md, "\n### Table 5.4: computation times (s)\n\nOurs on {} (CVT: clipping and 10 Lloyd iterations, including the final clip; the dual's optimisation is timed in its own table; CGAL: Mesh_3's refinement and 10 Lloyd iterations as it reports them, without reading its output); the thesis's on its machine (C++, one core).\n", crate::reproduce_ch4::machine())?;
    let mut cols: Vec<String> = ours.iter().map(|d| format!("ours: {}", d.name)).collect();
    let mut tds: Vec<String> = Vec::new();
    for t in thesis {
        if !tds.contains(&t.dataset) {
            tds.push(t.dataset.clone());
        }
    }
    cols.extend(tds.iter().map(|t| format!("thesis: {t}")));
    writeln!(md, "| method | {} |", cols.join(" | "))?;
    writeln!(md, "|---|{}", "---|".repeat(cols.len()))?;
    for m in METHODS {
        let mut cells: Vec<String> = ours
            .iter()
            .map(|d| {
                d.rows
                    .iter()
                    .find(|r| r.method == m && r.failed.is_none())
                    .map_or(dash(), |r| format!("{:.2}", r.seconds))
            })
            .collect();
        for td in &tds {
            cells.push(
                thesis
                    .iter()
                    .find(|t| &t.dataset == td && t.method == m)
                    .and_then(|t| t.seconds)
                    .map_or(dash(), |s| format!("{s}")),
            );
        }
        writeln!(md, "| {m} | {} |", cells.join(" | "))?;
    }
    Ok(())
}

/// The section of each analytic form and point cloud (its full table and its dual
/// tetrahedralisations), the legend, and Figures 5.5 and 5.6.
pub(super) fn main_sections(
    md: &mut String,
    sets: &[Dataset],
    pictures: &[String],
    samples: usize,
) -> Result<()> {
    for d in sets {
        writeln!(
            md,
            "\n## {} ({}; MC grid {}; {} CVT sites)\n",
            d.name, d.kind, d.grid, d.sites
        )?;
        full_table(md, d)?;
        if d.duals.len() > 1 {
            dual_table(md, d)?;
        }
    }
    writeln!(md, "\nDmean, Drmse ×1e-2 (units of the shape; data sets scaled to a largest box side of 2), Nmean, Nrmse in degrees ({samples} evaluation points a surface, both directions); Gmax, Gmean ×1e-2 of the cells (MC: inner cubes and clipped boundary cubes, pieces below 1e-9 h^3 left out); VQ1-4 means of the tetrahedra (CGAL's; the CVT's dual tetrahedralisation, 5.3.4: boundary sites projected onto S, then 10 iterations of Yan et al.'s constrained optimisation of the surface sites, `implicit_clip::dual`: equal work, the interior sites keep CVT1's 10 Lloyd iterations as CGAL's vertices have its 10; the variant with every site moving is in each data set's dual table); SQ1-4 means of the boundary triangles (CVT1 (10 it.): of the dual's boundary; the other CVT rows: of the clipped cells' surface); manifold = every edge in two triangles, oppositely oriented (Euler characteristic); seconds on {}.", crate::reproduce_ch4::machine())?;
    if !pictures.is_empty() {
        writeln!(md, "\n### Figures 5.5 and 5.6\n\nFigure 5.5: the distance of each surface triangle (its centroid) to the implicit form, one blue-to-red scale for both pictures (up to the larger 99th percentile). Figure 5.6: cell regularity, as cuts (the cells whose centroid lies behind the middle plane, coloured by G, as the other chapters' cuts) and on the surface (the G of the cell each surface triangle bounds: MC its clipped cube, CVT its clipped Voronoi cell), on the G colour scale of the other chapters' pictures.\n")?;
        for p in pictures {
            writeln!(md, "{p}")?;
        }
    }
    Ok(())
}

/// The dual tetrahedralisations of a data set's CVT1 (10 it.) sites.
fn dual_table(md: &mut String, d: &Dataset) -> Result<()> {
    writeln!(md, "\nThe dual tetrahedralisation of the CVT1 (10 it.) sites (5.3.4; the last line, equal work, is the one in the table above and in the verdicts; CGAL's 10 Lloyd iterations move all its vertices):\n")?;
    writeln!(md, "| dual | tets | VQ1 | VQ2 | VQ3 | VQ4 | SQ1 | SQ2 | SQ3 | SQ4 | closed manifold | seconds |")?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|")?;
    for v in &d.duals {
        let [v1, v2, v3, v4] = q4(Some(v.vq));
        let [s1, s2, s3, s4] = q4(Some(v.sq));
        writeln!(
            md,
            "| {} | {} | {v1} | {v2} | {v3} | {v4} | {s1} | {s2} | {s3} | {s4} | {} | {:.2} |",
            v.label,
            v.tets,
            if v.manifold { "yes" } else { "no" },
            v.seconds
        )?;
    }
    Ok(())
}

/// Figure 5.7's section: the ranking, Dmean per mesh, and every measure on every mesh.
pub(super) fn psb_section(
    md: &mut String,
    psb_sets: &[Dataset],
    dir: &str,
    grid: usize,
    fig_dir: &Path,
) -> Result<()> {
    writeln!(md, "\n## Figure 5.7: accuracy on the Princeton segmentation benchmark\n\n{} meshes of `{}` (the thesis: 97 meshes of 5 categories, MC grids of 50^3-100^3 by category, Poisson reconstructions), each as its signed distance, MC grid {}^3 for all; the CVT with MC's inner-cube count.\n", psb_sets.len(), dir, grid)?;
    let mut figs = Vec::new();
    md.push_str(&ranking(psb_sets, fig_dir, &mut figs)?);
    for f in figs {
        writeln!(md, "\n{f}")?;
    }
    dmean_table(md, psb_sets)?;
    writeln!(
        md,
        "\n<details><summary>Every measure on every mesh</summary>\n"
    )?;
    for d in psb_sets {
        writeln!(
            md,
            "\n#### {} (MC grid {}; {} sites)\n",
            d.name, d.grid, d.sites
        )?;
        full_table(md, d)?;
    }
    writeln!(md, "\n</details>")?;
    Ok(())
}

/// Dmean of each method on each benchmark mesh, and the most accurate.
fn dmean_table(md: &mut String, psb_sets: &[Dataset]) -> Result<()> {
    writeln!(md, "\nDmean ×1e-2 per mesh:\n")?;
    writeln!(
        md,
        "| mesh | MC grid | sites | {} | most accurate |",
        METHODS.join(" | ")
    )?;
    writeln!(md, "|---|---|---|{}---|", "---|".repeat(METHODS.len()))?;
    for d in psb_sets {
        let vals: Vec<f64> = METHODS
            .iter()
            .map(|m| {
                d.rows
                    .iter()
                    .find(|r| r.method == *m)
                    .and_then(|r| r.acc)
                    .map_or(f64::NAN, |a| a.d_mean * 100.0)
            })
            .collect();
        let best = ranks(&vals)
            .iter()
            .position(|&r| r < 1.5)
            .map_or("–", |i| METHODS[i]);
        writeln!(
            md,
            "| {} | {} | {} | {} | {best} |",
            d.name,
            d.grid,
            d.sites,
            vals.iter()
                .map(|v| if v.is_finite() {
                    format!("{v:.4}")
                } else {
                    dash()
                })
                .collect::<Vec<_>>()
                .join(" | ")
        )?;
    }
    Ok(())
}
