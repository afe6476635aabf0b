//! `vcvt regularity`: the regularity criteria of a per-cell CSV, its histogram of G.

use crate::cells;
use crate::report::{print_json, write_failure, Failure, Log};
use clap::Args;
use cvt_render::histogram as plot;
use regularity::criteria::{Criteria, Dim, Histogram};
use serde::Serialize;
use std::fs::File;
use std::io::Write;
use std::path::PathBuf;

#[derive(Args, Debug)]
#[command(after_help = "\
Example:
  vcvt clip --mesh fixtures/cube.obj --sites sites.xyz --out cells.csv
  vcvt regularity cells.csv --png hist.png
      the criteria of thesis 3.3 (Gmax, Gmean, Gmedian, Grmse, Gstd) of those cells as JSON,
      their histogram of G on stderr and as a picture")]
pub(crate) struct RegularityArgs {
    /// Per-cell CSV: header `index,volume,cx,cy,cz,boundary,g` (at least `boundary` and `g`,
    /// any order), one row per cell; `nan` as g marks an empty cell.
    pub(crate) cells: PathBuf,
    /// Draw the histogram of G as a PNG picture.
    #[arg(long, value_name = "HIST.png")]
    pub(crate) png: Option<PathBuf>,
    /// Dimension of the tessellation, 2 or 3 (default: 2 when every row has cz = 0 exactly,
    /// else 3; required when the file has no cz column).
    #[arg(long, value_name = "2|3", value_parser = clap::value_parser!(u32).range(2..=3))]
    pub(crate) dim: Option<u32>,
}

/// The criteria of a set of cells in the JSON summary of `vcvt regularity`.
#[derive(Serialize)]
pub(crate) struct CriteriaSummary {
    pub(crate) cells: usize,
    pub(crate) g_max: f64,
    pub(crate) g_mean: f64,
    pub(crate) g_median: f64,
    pub(crate) g_rmse: f64,
    pub(crate) g_std: f64,
    pub(crate) g_min: f64,
}

impl From<&Criteria> for CriteriaSummary {
    fn from(c: &Criteria) -> CriteriaSummary {
        CriteriaSummary {
            cells: c.cells,
            g_max: c.g_max,
            g_mean: c.g_mean,
            g_median: c.g_median,
            g_rmse: c.g_rmse,
            g_std: c.g_std,
            g_min: c.g_min,
        }
    }
}

/// The fixed-bin histogram in the JSON summary of `vcvt regularity`.
#[derive(Serialize)]
pub(crate) struct HistogramSummary {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    pub(crate) counts: Vec<u64>,
    pub(crate) below: u64,
    pub(crate) above: u64,
}

#[derive(Serialize)]
pub(crate) struct RegularitySummary {
    pub(crate) cells: usize,
    pub(crate) g_max: Option<f64>,
    pub(crate) g_mean: Option<f64>,
    pub(crate) g_median: Option<f64>,
    pub(crate) g_rmse: Option<f64>,
    pub(crate) g_std: Option<f64>,
    pub(crate) dimension: u32,
    pub(crate) g_optimal: f64,
    pub(crate) g_min: Option<f64>,
    pub(crate) empty_cells: usize,
    pub(crate) boundary_cells: usize,
    pub(crate) interior: Option<CriteriaSummary>,
    pub(crate) histogram: HistogramSummary,
}

/// The dimension of `vcvt regularity`: `--dim`, else detected from the `cz` column (with a
/// note on stderr).
pub(crate) fn regularity_dim(
    args: &RegularityArgs,
    cz: cells::Cz,
    log: &Log,
) -> Result<Dim, Failure> {
    let file = args.cells.display();
    if let Some(m) = args.dim {
        let dim = Dim::from_m(m)
            .ok_or_else(|| Failure::Input(format!("--dim {m}: the dimension is 2 or 3")))?;
        if let (Dim::Two, cells::Cz::NonZero { line, value }) = (dim, cz) {
            log.warn(&format!(
                "{file}:{line}: cz = {value:?} is not 0, but --dim 2 treats the cells as 2D"
            ));
        }
        return Ok(dim);
    }
    match cz {
        cells::Cz::Missing => Err(Failure::Input(format!(
            "{file}:1: no column `cz` to detect the dimension from: give --dim 2 or --dim 3"
        ))),
        cells::Cz::AllZero => {
            log.info(&format!(
                "{file}: dimension 2 (every cz is 0; --dim 3 for 3D cells whose centroids \
                 all lie in the plane z = 0)"
            ));
            Ok(Dim::Two)
        }
        cells::Cz::NonZero { line, .. } => {
            log.info(&format!("{file}: dimension 3 (line {line} has cz != 0)"));
            Ok(Dim::Three)
        }
    }
}

pub(crate) fn regularity_command(args: &RegularityArgs, log: &Log) -> Result<(), Failure> {
    let csv = cells::read_cells_csv(&args.cells).map_err(|e| Failure::Input(e.to_string()))?;
    let dim = regularity_dim(args, csv.cz, log)?;
    let all = Criteria::of(&csv.g, dim);
    let interior = Criteria::of_interior(&csv.g, &csv.boundary, dim);
    let hist = Histogram::fixed(dim).filled(&csv.g);
    let cells = csv.g.len();
    let empty_cells = csv.g.iter().filter(|g| !g.is_finite()).count();
    let boundary_cells = csv.boundary.iter().filter(|&&b| b).count();
    if !log.quiet {
        let mut text = format!(
            "G of {} non-empty cells of {} (dimension {}, G{} = {:.7}; {} empty), fixed bins of \
             {:.4}:\n",
            cells - empty_cells,
            args.cells.display(),
            dim.m(),
            dim.m(),
            dim.g_optimal(),
            empty_cells,
            hist.bin_width()
        );
        text.push_str(&hist.to_text(50));
        let _ = std::io::stderr().lock().write_all(text.as_bytes());
    }
    if let Some(path) = &args.png {
        let rgb = plot::render(&plot::HistogramPlot {
            hist: &hist,
            dim,
            cells,
            empty_cells,
            boundary_cells,
            all: all.as_ref(),
            interior: interior.as_ref(),
        })
        .map_err(|e| Failure::Other(e.to_string()))?;
        File::create(path)
            .and_then(|f| plot::write_png(f, &rgb, plot::WIDTH, plot::HEIGHT))
            .map_err(|e| write_failure(path, &e))?;
        log.info(&format!("wrote the histogram to {}", path.display()));
    }
    print_json(&RegularitySummary {
        cells,
        g_max: all.map(|c| c.g_max),
        g_mean: all.map(|c| c.g_mean),
        g_median: all.map(|c| c.g_median),
        g_rmse: all.map(|c| c.g_rmse),
        g_std: all.map(|c| c.g_std),
        dimension: dim.m(),
        g_optimal: dim.g_optimal(),
        g_min: all.map(|c| c.g_min),
        empty_cells,
        boundary_cells,
        interior: interior.as_ref().map(CriteriaSummary::from),
        histogram: HistogramSummary {
            lo: hist.lo,
            hi: hist.hi,
            counts: hist.counts.clone(),
            below: hist.below,
            above: hist.above,
        },
    })
}
