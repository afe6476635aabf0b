//! The chapter's configuration, `xtask/configs/ch5.ron`.

use serde::Deserialize;

#[derive(Deserialize)]
pub(super) struct Config {
    pub(super) samples: usize,
    pub(super) quick_samples: usize,
    pub(super) analytic: AnalyticCfg,
    pub(super) clouds: Vec<CloudCfg>,
    pub(super) psb: PsbCfg,
    pub(super) mc_speed_sizes: Vec<usize>,
    pub(super) quick_mc_speed_sizes: Vec<usize>,
    pub(super) thesis: Vec<ThesisRow>,
}

#[derive(Deserialize)]
pub(super) struct AnalyticCfg {
    pub(super) shapes: Vec<String>,
    pub(super) grid: usize,
    pub(super) quick_grid: usize,
}

#[derive(Deserialize)]
pub(super) struct CloudCfg {
    pub(super) name: String,
    pub(super) path: String,
    pub(super) grid: usize,
    pub(super) quick_grid: usize,
    pub(super) cgal_timeout_s: u64,
    pub(super) figures: bool,
    /// The reconstructions to run, each a data set of its own: "poisson" (screened Poisson,
    /// crate `poisson`, the thesis's) and / or "imls" (`implicit_clip::points::ImlsSurface`).
    /// Figures are drawn for the first.
    pub(super) reconstructions: Vec<String>,
}

#[derive(Deserialize)]
pub(super) struct PsbCfg {
    pub(super) dir: String,
    pub(super) grid: usize,
    pub(super) quick_grid: usize,
    pub(super) quick_models: Vec<u32>,
    pub(super) cgal_timeout_s: u64,
}

/// One row of the thesis's Tables 5.1-5.4.
#[derive(Deserialize)]
pub(super) struct ThesisRow {
    pub(super) dataset: String,
    pub(super) method: String,
    #[serde(default)]
    pub(super) acc: Option<(f64, f64, f64, f64)>,
    #[serde(default)]
    pub(super) g: Option<(f64, f64)>,
    #[serde(default)]
    pub(super) vq: Option<(f64, f64, f64, f64)>,
    #[serde(default)]
    pub(super) sq: Option<(f64, f64, f64, f64)>,
    #[serde(default)]
    pub(super) seconds: Option<f64>,
}
