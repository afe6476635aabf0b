//! Pictures of centroidal Voronoi tessellations, as PNG files, with no GPU and no system
//! fonts (DejaVu Sans is compiled in).
//!
//! - [`tessellation`]: clipped cells coloured by their G (eq. 3.4) with the workspace's one
//!   colour map ([`colormap::ColorScale`], blue regular to red far from it) and a
//!   colour bar; 2D cells filled, 3D a cut (cells whose centroid lies behind a plane),
//!   flat-shaded with a light, from a fixed camera — thesis Figures 3.6, 3.8, 3.9, 4.4-4.9;
//! - [`histogram`]: the histogram of G over fixed bins (Figures 3.7, 4.5, 4.6);
//! - [`curves`]: line charts with labelled axes (Figure 4.10);
//! - [`surface`]: a closed triangle surface coloured by one value per triangle, z-buffered and
//!   flat-shaded, from a chosen [`surface::View`], with a colour bar (Figures 5.5, 5.6);
//! - [`bars`]: grouped bar charts with a legend and optional error bars (Figure 5.7);
//! - [`colormap`]: the workspace's one colour map and the scale from G to colour.
//!
//! Used by `vcvt` (`--png`) and by `cargo xtask reproduce`.

pub mod bars;
pub mod colormap;
pub mod curves;
pub mod histogram;
pub mod sheet;
pub mod surface;
pub mod tessellation;

/// Why a picture could not be drawn.
#[derive(Debug)]
pub enum RenderError {
    /// The plot's input is not admissible (the message names the element and the problem).
    Input(String),
    /// The bundled DejaVu Sans font cannot be parsed.
    Font,
    /// The drawing backend failed.
    Draw {
        /// What was being drawn (`"the legend"`, `"the bars"`, ...).
        what: &'static str,
        /// The backend's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::Input(m) => f.write_str(m),
            RenderError::Font => f.write_str("the bundled DejaVu Sans font cannot be parsed"),
            RenderError::Draw { what, source } => write!(f, "cannot draw {what}: {source}"),
        }
    }
}

impl std::error::Error for RenderError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RenderError::Draw { source, .. } => Some(&**source),
            _ => None,
        }
    }
}

/// Writes an RGB buffer as a PNG file at `path` (creating parent directories).
pub fn save_png(
    path: &std::path::Path,
    rgb: &[u8],
    width: u32,
    height: u32,
) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let f = std::fs::File::create(path)?;
    histogram::write_png(f, rgb, width, height)
}
