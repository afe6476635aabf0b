//! What the measurements produce: one row per method, the data sets, the surfaces and cells
//! kept for the figures.

use glam::DVec3;
use regularity::surface::Accuracy;

/// MC boundary pieces smaller than this many cube volumes are left out of Gmax and Gmean.
pub(super) const MIN_PIECE: f64 = 1e-9;

/// The methods, in the thesis's order.
pub(super) const METHODS: [&str; 5] = [
    "MC",
    "CGAL (10 it.)",
    "CVT1 (0 it.)",
    "CVT1 (10 it.)",
    "CVT2 (10 it.)",
];

/// One method's row.
pub(super) struct Row {
    pub(super) method: &'static str,
    pub(super) acc: Option<Accuracy>,
    /// (Gmax, Gmean) of the cells.
    pub(super) g: Option<(f64, f64)>,
    pub(super) vq: Option<[f64; 4]>,
    pub(super) sq: Option<[f64; 4]>,
    /// Closed oriented 2-manifold boundary, Euler characteristic.
    pub(super) manifold: Option<(bool, i64)>,
    pub(super) seconds: f64,
    pub(super) size: String,
    /// Why the method has no numbers (e.g. CGAL stopped at its time limit).
    pub(super) failed: Option<String>,
    /// Why its accuracy was not measured.
    pub(super) acc_note: Option<String>,
}

impl Row {
    pub(super) fn failed(method: &'static str, why: String) -> Row {
        Row {
            method,
            acc: None,
            g: None,
            vq: None,
            sq: None,
            manifold: None,
            seconds: f64::NAN,
            size: "–".into(),
            failed: Some(why),
            acc_note: None,
        }
    }
}

/// A data set's rows.
pub(super) struct Dataset {
    pub(super) name: String,
    pub(super) kind: &'static str,
    pub(super) grid: String,
    pub(super) sites: usize,
    pub(super) rows: Vec<Row>,
    /// The dual tetrahedralisations of the CVT1 (10 it.) sites (5.3.4).
    pub(super) duals: Vec<DualVariant>,
}

/// A triangle surface with one value per triangle, for the pictures.
pub(super) struct Painted {
    pub(super) vertices: Vec<DVec3>,
    pub(super) triangles: Vec<[u32; 3]>,
    pub(super) values: Vec<f64>,
}

/// One dual tetrahedralisation of the CVT1 (10 it.) sites.
pub(super) struct DualVariant {
    pub(super) label: &'static str,
    pub(super) vq: [f64; 4],
    pub(super) sq: [f64; 4],
    pub(super) seconds: f64,
    pub(super) tets: usize,
    pub(super) manifold: bool,
}

/// The surfaces of Figures 5.5 and 5.6 for one data set, and its dual variants.
#[derive(Default)]
pub(super) struct FigureSurfaces {
    /// The dual tetrahedralisations measured (the last is the one in the tables).
    pub(super) duals: Vec<DualVariant>,
    /// MC's surface: (distance, G of the cube).
    pub(super) mc: Option<(Painted, Vec<f64>)>,
    /// CVT1 (10 it.) surface with the G of each triangle's cell.
    pub(super) cvt1_g: Option<Painted>,
    /// CVT2 (10 it.) surface with the distance of each triangle to the reference.
    pub(super) cvt2_d: Option<Painted>,
    /// MC's cells (inner cubes and clipped boundary cubes) for the cut of Figure 5.6.
    pub(super) mc_cells: Option<CutCells>,
    /// CVT1 (10 it.)'s clipped cells for the cut of Figure 5.6.
    pub(super) cvt1_cells: Option<CutCells>,
}

/// Cells with their closed boundaries, for `cvt_render::tessellation::render3`.
pub(super) struct CutCells {
    pub(super) cells: Vec<voronoi_clip::Cell>,
    pub(super) meshes: Vec<voronoi_clip::CellMesh>,
}
