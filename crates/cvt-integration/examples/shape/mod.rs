//! The shape named by an example's first argument: `square` (the unit square), `star` (the
//! five-branch star of radii 1 and 0.382) or the path of a closed triangle mesh (OBJ, STL,
//! PLY, OFF, glTF), as a CVT domain. Shared by `cvt-opt`'s `lbfgs_compare` and `hier-cvt`'s
//! `hier` (which includes this file by path).
use cvt_opt::{Domain, Tessellated};
use voronoi_clip::clip2::Polygon;
use voronoi_clip::{MeshDomain, PolygonDomain};

/// The domain of `word` (see the module docs); panics on a bad shape, as examples do.
pub fn domain(word: &str) -> Box<dyn Domain> {
    match word {
        "square" => Box::new(Tessellated::new(PolygonDomain::new(
            Polygon::try_square(1.0).unwrap(),
        ))),
        "star" => Box::new(Tessellated::new(PolygonDomain::new(
            Polygon::try_star(5, 1.0, 0.382).unwrap(),
        ))),
        path => Box::new(Tessellated::new(MeshDomain::new(
            voronoi_clip::mesh::load_validated(std::path::Path::new(path))
                .unwrap()
                .0,
            0,
        ))),
    }
}
