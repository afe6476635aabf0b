//! Tests of `voronoi_clip::clip2`: clipped Voronoi tessellations of simple polygons (thesis
//! section 6.1 in 2D, eq. 2.10), against independent oracles (brute-force half-plane cells
//! clipped with Sutherland-Hodgman), exact lattice answers and conservation of area.

use glam::{DMat2, DVec2};
use proptest::prelude::*;
use regularity::{polygon_moments, Moments2, G2_HEXAGON};
use std::time::Instant;
use voronoi_clip::clip2::{clip_voronoi_2d, Cell2, Clip2Error, Polygon};
use voronoi_clip::mesh::MeshError;

// ---------------------------------------------------------------- helpers

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn in_box(&mut self, lo: DVec2, hi: DVec2) -> DVec2 {
        DVec2::new(
            lo.x + (hi.x - lo.x) * self.f(),
            lo.y + (hi.y - lo.y) * self.f(),
        )
    }
}

fn bbox(p: &Polygon) -> (DVec2, DVec2) {
    let lo = p
        .vertices
        .iter()
        .fold(DVec2::splat(f64::MAX), |a, &b| a.min(b));
    let hi = p
        .vertices
        .iter()
        .fold(DVec2::splat(f64::MIN), |a, &b| a.max(b));
    (lo, hi)
}

/// `n` uniform random sites inside `poly` (rejection from its bounding box).
fn sites_inside(poly: &Polygon, n: usize, seed: u64) -> Vec<DVec2> {
    let (lo, hi) = bbox(poly);
    let mut r = Rng(seed | 1);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let p = r.in_box(lo, hi);
        if poly.contains(p) {
            out.push(p);
        }
    }
    out
}

/// `n` random sites in the bounding box enlarged by `grow` on each side (many outside).
fn sites_around(poly: &Polygon, n: usize, grow: f64, seed: u64) -> Vec<DVec2> {
    let (lo, hi) = bbox(poly);
    let d = (hi - lo) * grow;
    let mut r = Rng(seed | 1);
    (0..n).map(|_| r.in_box(lo - d, hi + d)).collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn total_area(cells: &[Cell2]) -> f64 {
    let mut s = regularity::CompensatedSum::ZERO;
    for c in cells {
        s.add(c.area);
    }
    s.value()
}

fn mat_err(a: DMat2, b: DMat2) -> f64 {
    (a.x_axis - b.x_axis).abs().max_element() + (a.y_axis - b.y_axis).abs().max_element()
}

/// The moments of a cell recomputed from its loops (Green's theorem, apex at each loop's first
/// vertex, shifted to the origin), and checks that every loop is closed (>= 3 distinct
/// consecutive points) and counter-clockwise.
fn loops_moments(c: &Cell2) -> Moments2 {
    let mut total = Moments2::ZERO;
    for lp in &c.loops {
        assert!(
            lp.len() >= 3,
            "cell {}: loop of {} points",
            c.site,
            lp.len()
        );
        for i in 0..lp.len() {
            assert_ne!(
                lp[i],
                lp[(i + 1) % lp.len()],
                "cell {}: repeated point",
                c.site
            );
        }
        let o = lp[0];
        let m = polygon_moments(lp, o);
        // polygon_moments returns positive area either way: check orientation separately
        let signed: f64 = (0..lp.len())
            .map(|i| (lp[i] - o).perp_dot(lp[(i + 1) % lp.len()] - o))
            .sum();
        assert!(signed >= -1e-12, "cell {}: clockwise loop", c.site);
        // shift to the origin: first += A o, second += o f^T + f o^T + A o o^T
        let f = m.first + o * m.area;
        let s = m.second
            + regularity::outer2(o, m.first)
            + regularity::outer2(m.first, o)
            + regularity::outer2(o, o * m.area);
        total.area += m.area;
        total.first += f;
        total.second += s;
    }
    total
}

/// Checks one cell against its loops: reported area, centroid and second moment.
fn check_cell_against_loops(c: &Cell2, scale: f64) {
    let m = loops_moments(c);
    let tol = 1e-12 * scale * scale;
    assert!(
        (m.area - c.area).abs() <= tol,
        "cell {}: loops area {} vs {}",
        c.site,
        m.area,
        c.area
    );
    if c.area > 1e-9 * scale * scale {
        let cen = m.first / m.area;
        assert!(
            (cen - c.centroid).length() <= 1e-9 * scale,
            "cell {}: centroid {cen} vs {}",
            c.site,
            c.centroid
        );
        let central = m.second - regularity::outer2(m.first, m.first / m.area);
        assert!(
            mat_err(central, c.second) <= 1e-9 * scale.powi(4),
            "cell {}: second moment",
            c.site
        );
    }
}

/// Brute-force Voronoi cell of `sites[i]`: a big box clipped by every bisector half-plane.
fn brute_voronoi(sites: &[DVec2], i: usize, big: f64) -> Vec<DVec2> {
    let s = sites[i];
    let mut poly = vec![
        DVec2::new(-big, -big),
        DVec2::new(big, -big),
        DVec2::new(big, big),
        DVec2::new(-big, big),
    ];
    for (j, &t) in sites.iter().enumerate() {
        if j == i || t == s {
            continue;
        }
        // keep (t - s) . x <= (|t|^2 - |s|^2) / 2
        let n = t - s;
        let c = n.dot((t + s) * 0.5);
        poly = clip_halfplane(&poly, n, c);
        if poly.is_empty() {
            break;
        }
    }
    poly
}

/// Sutherland-Hodgman against the half-plane `n . x <= c` (works for any subject polygon; the
/// result may contain zero-width bridges that do not change its moments).
fn clip_halfplane(poly: &[DVec2], n: DVec2, c: f64) -> Vec<DVec2> {
    let mut out = Vec::new();
    let k = poly.len();
    for i in 0..k {
        let (p, q) = (poly[i], poly[(i + 1) % k]);
        let (fp, fq) = (n.dot(p) - c, n.dot(q) - c);
        if fp <= 0.0 {
            out.push(p);
        }
        if (fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0) {
            out.push(p + (q - p) * (fp / (fp - fq)));
        }
    }
    out
}

/// Oracle: moments (about the origin) of `poly ∩ cell(i)`, by clipping the polygon with every
/// bisector half-plane of site `i` in turn (Sutherland-Hodgman, `O(n m)`).
fn oracle_moments(poly: &Polygon, sites: &[DVec2], i: usize) -> Moments2 {
    let s = sites[i];
    let mut sub = poly.vertices.clone();
    for (j, &t) in sites.iter().enumerate() {
        if j == i || t == s {
            continue;
        }
        let n = t - s;
        sub = clip_halfplane(&sub, n, n.dot((t + s) * 0.5));
        if sub.is_empty() {
            break;
        }
    }
    let mut m = Moments2::ZERO;
    for e in 0..sub.len() {
        m.add_tri(sub[e], sub[(e + 1) % sub.len()]);
    }
    m
}

fn compare_with_oracle(poly: &Polygon, sites: &[DVec2], cells: &[Cell2], tol: f64) {
    let mut seen = std::collections::HashSet::new();
    for (i, c) in cells.iter().enumerate() {
        assert_eq!(c.site as usize, i);
        let key = ((sites[i].x + 0.0).to_bits(), (sites[i].y + 0.0).to_bits());
        if !seen.insert(key) {
            assert_eq!(c.area, 0.0, "duplicate site {i} must be empty");
            continue;
        }
        let o = oracle_moments(poly, sites, i);
        assert!(
            (o.area - c.area).abs() <= tol,
            "site {i} at {}: area {} vs oracle {}",
            sites[i],
            c.area,
            o.area
        );
        if o.area > 1e-6 {
            let oc = o.first / o.area;
            assert!(
                (oc - c.centroid).length() <= tol.sqrt(),
                "site {i}: centroid {} vs oracle {oc}",
                c.centroid
            );
        }
    }
}

fn check_all(poly: &Polygon, sites: &[DVec2]) -> Vec<Cell2> {
    let cells = clip_voronoi_2d(poly, sites).expect("clip");
    assert_eq!(cells.len(), sites.len());
    let (lo, hi) = bbox(poly);
    let scale = (hi - lo).max_element();
    for c in &cells {
        check_cell_against_loops(c, scale);
        assert!(c.area >= -1e-15 * scale * scale);
    }
    let a = total_area(&cells);
    assert!(
        rel(a, poly.area()) < 1e-12,
        "{} sites: area sum {a} vs polygon {} (rel {:e})",
        sites.len(),
        poly.area(),
        rel(a, poly.area())
    );
    cells
}

fn thesis_star() -> Polygon {
    Polygon::new(Polygon::star(5, 1.0, 0.382).vertices).unwrap()
}

// ---------------------------------------------------------------- polygons

#[test]
fn polygon_validation_errors_name_the_element() {
    let v = |x: f64, y: f64| DVec2::new(x, y);
    assert_eq!(
        Polygon::new(vec![v(0., 0.), v(1., 0.)]),
        Err(Clip2Error::TooFewVertices { count: 2 })
    );
    assert!(matches!(
        Polygon::new(vec![v(0., 0.), v(1., 0.), v(f64::NAN, 1.)]),
        Err(Clip2Error::BadVertex {
            index: 2,
            axis: 0,
            ..
        })
    ));
    assert!(matches!(
        Polygon::new(vec![v(0., 0.), v(1., 0.), v(1., f64::INFINITY)]),
        Err(Clip2Error::BadVertex {
            index: 2,
            axis: 1,
            ..
        })
    ));
    assert_eq!(
        Polygon::new(vec![v(0., 0.), v(1., 0.), v(1., 0.), v(0., 1.)]),
        Err(Clip2Error::RepeatedVertex { index: 1, next: 2 })
    );
    assert_eq!(
        Polygon::new(vec![v(0., 0.), v(1., 0.), v(0., 1.), v(0., 0.)]),
        Err(Clip2Error::RepeatedVertex { index: 3, next: 0 })
    );
    // bow tie: edges 0 (0,0)-(1,1) and 2 (1,0)-(0,1) cross
    assert_eq!(
        Polygon::new(vec![v(0., 0.), v(1., 1.), v(1., 0.), v(0., 1.)]),
        Err(Clip2Error::SelfIntersection {
            edge_a: 0,
            edge_b: 2
        })
    );
    // a vertex touching a non-adjacent edge
    assert!(matches!(
        Polygon::new(vec![v(0., 0.), v(2., 0.), v(2., 2.), v(1., 0.), v(0., 2.)]),
        Err(Clip2Error::SelfIntersection { .. })
    ));
    // collinear triangle (zero area, folds back)
    assert!(matches!(
        Polygon::new(vec![v(0., 0.), v(1., 1.), v(2., 2.)]),
        Err(Clip2Error::SelfIntersection { .. })
    ));
    // a spike: edge folds back over the previous one
    assert!(matches!(
        Polygon::new(vec![v(0., 0.), v(2., 0.), v(1., 0.), v(1., 1.)]),
        Err(Clip2Error::SelfIntersection { .. })
    ));
    // signed zeros are equal coordinates: a fold along x = ±0, and the orientation found at
    // the true lexicographic minimum (0, 0), not at (-0, 2)
    assert!(matches!(
        Polygon::new(vec![v(0., 0.), v(-0., 2.), v(-0., 1.), v(1., 1.)]),
        Err(Clip2Error::SelfIntersection { .. })
    ));
    let z = Polygon::new(vec![v(0., 0.), v(1., 0.), v(1., 2.), v(0., 2.), v(-0., 1.)]).unwrap();
    assert!((z.area() - 2.0).abs() < 1e-15, "{}", z.area());
    // collinear consecutive edges that continue straight on are fine
    let ok = Polygon::new(vec![v(0., 0.), v(1., 0.), v(2., 0.), v(2., 1.)]).unwrap();
    assert!((ok.area() - 1.0).abs() < 1e-15);
    // invalid built-in parameters: typed errors, no panic
    assert!(matches!(
        Polygon::try_star(1, 1.0, 0.5),
        Err(Clip2Error::BadParameter {
            name: "branches",
            ..
        })
    ));
    assert!(matches!(
        Polygon::try_square(f64::NAN),
        Err(Clip2Error::BadParameter { name: "side", .. })
    ));
    assert!(clip_voronoi_2d(&Polygon::star(1, 1.0, 0.5), &[DVec2::ZERO]).is_err());
    assert!(clip_voronoi_2d(&Polygon::square(0.0), &[DVec2::ZERO]).is_err());
    // a bad site names its index
    assert!(matches!(
        clip_voronoi_2d(
            &Polygon::square(1.0),
            &[DVec2::ZERO, DVec2::new(0.1, f64::NAN)]
        ),
        Err(Clip2Error::BadSite {
            index: 1,
            axis: 1,
            ..
        })
    ));
}

#[test]
fn orientation_is_normalized_and_area_positive() {
    let sq = Polygon::square(2.0);
    let cw: Vec<DVec2> = sq.vertices.iter().rev().copied().collect();
    let p = Polygon::new(cw).unwrap();
    assert!((p.area() - 4.0).abs() < 1e-15);
    let star = thesis_star();
    assert!(star.area() > 0.0);
    assert_eq!(star.vertices.len(), 10);
    // a pentagram star with these radii: area = 10 * (1/2) r_o r_i sin(36°)
    let expect = 10.0 * 0.5 * 1.0 * 0.382 * (std::f64::consts::PI / 5.0).sin();
    assert!(rel(star.area(), expect) < 1e-14);
}

#[test]
fn contains_is_exact() {
    let star = thesis_star();
    assert!(star.contains(DVec2::ZERO));
    assert!(!star.contains(DVec2::new(0.9, 0.9)));
    for &v in &star.vertices {
        assert!(star.contains(v), "vertices are on the boundary");
    }
    let sq = Polygon::square(2.0);
    assert!(sq.contains(DVec2::new(1.0, 0.3)));
    assert!(!sq.contains(DVec2::new(1.0 + f64::EPSILON, 0.3)));
    assert!(sq.contains(DVec2::new(1.0 - f64::EPSILON / 2.0, 0.3)));
    assert!(
        !sq.contains(DVec2::new(2.0, 1.0)),
        "on the line of an edge, outside it"
    );
}

#[test]
fn load_names_file_and_line() {
    let dir = std::env::temp_dir().join(format!("clip2-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.txt");
    std::fs::write(&good, "# a square\n0 0\n1 0   # comment\n\n1 1\n0 1\n").unwrap();
    let p = Polygon::load(&good).unwrap();
    assert_eq!(p.vertices.len(), 4);
    assert!((p.area() - 1.0).abs() < 1e-15);
    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "0 0\n1 0\n1 x\n").unwrap();
    match Polygon::load(&bad) {
        Err(Clip2Error::Read(MeshError::Parse { path, line, .. })) => {
            assert_eq!(path, bad);
            assert_eq!(line, 3);
        }
        other => panic!("{other:?}"),
    }
    std::fs::write(&bad, "0 0\n1 0 2\n").unwrap();
    assert!(matches!(
        Polygon::load(&bad),
        Err(Clip2Error::Read(MeshError::Parse { line: 2, .. }))
    ));
    std::fs::write(&bad, "# bow tie\n0 0\n1 1\n1 0\n0 1\n").unwrap();
    match Polygon::load(&bad) {
        Err(e @ Clip2Error::InFile { line: 2, .. }) => {
            assert!(e.to_string().contains("bad.txt:2"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    std::fs::write(&bad, "0 0\n1 0\n\n1 0\n0 1\n").unwrap();
    assert!(matches!(
        Polygon::load(&bad),
        Err(Clip2Error::InFile { line: 2, .. })
    ));
    match Polygon::load(&dir.join("missing.txt")) {
        Err(e @ Clip2Error::Read(MeshError::Io { .. })) => {
            let text = e.to_string();
            assert!(text.starts_with("cannot read ") && text.contains("missing.txt: "));
            assert!(std::error::Error::source(&e).is_some());
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------- conservation and oracles

#[test]
fn areas_sum_to_polygon_area_random_sites() {
    for poly in [Polygon::square(2.0), thesis_star()] {
        for (n, seed) in [(100usize, 1u64), (1000, 2), (10_000, 3)] {
            check_all(&poly, &sites_inside(&poly, n, seed));
            // also with sites outside the polygon
            let cells = check_all(&poly, &sites_around(&poly, n, 0.3, seed + 100));
            assert!(
                cells.iter().any(|c| c.area == 0.0),
                "some outside cells are empty"
            );
        }
    }
}

#[test]
fn cells_match_brute_force_oracle() {
    for (k, poly) in [Polygon::square(2.0), thesis_star()].iter().enumerate() {
        let sites = sites_around(poly, 150, 0.2, 7 + k as u64);
        let cells = check_all(poly, &sites);
        compare_with_oracle(poly, &sites, &cells, 1e-11);
    }
}

#[test]
fn far_cells_equal_the_unclipped_voronoi_polygon() {
    let poly = Polygon::square(2.0);
    let sites = sites_inside(&poly, 400, 11);
    let cells = check_all(&poly, &sites);
    let mut interior = 0;
    for (i, c) in cells.iter().enumerate() {
        if c.boundary {
            continue;
        }
        interior += 1;
        assert_eq!(c.loops.len(), 1);
        // a small initial box: its corners enter the half-plane constructions
        let v = brute_voronoi(&sites, i, 3.0);
        let m = polygon_moments(&v, sites[i]);
        assert!(
            rel(c.area, m.area) < 1e-12,
            "site {i}: {} vs {} {:?} {:?}",
            c.area,
            m.area,
            c.loops,
            v
        );
        assert!((c.centroid - (sites[i] + m.centroid())).length() < 1e-12);
        // the same vertices (the brute-force polygon may repeat a vertex)
        for &p in &c.loops[0] {
            assert!(
                v.iter().any(|&q| (p - q).length() < 1e-12),
                "site {i}: vertex {p} not in the Voronoi polygon"
            );
        }
        for &q in &v {
            assert!(c.loops[0].iter().any(|&p| (p - q).length() < 1e-12));
        }
    }
    assert!(interior > 250, "{interior} interior cells");
}

#[test]
fn single_site_and_all_sites_outside() {
    let star = thesis_star();
    let cells = check_all(&star, &[DVec2::new(5.0, 5.0)]);
    assert!(cells[0].boundary);
    assert!(rel(cells[0].area, star.area()) < 1e-14);
    assert_eq!(cells[0].loops.len(), 1);
    // all sites outside, around the star
    let sites: Vec<DVec2> = (0..12)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 12.0;
            DVec2::new(a.cos(), a.sin()) * 1.5
        })
        .collect();
    let cells = check_all(&star, &sites);
    compare_with_oracle(&star, &sites, &cells, 1e-12);
    // each branch of the star lies in a sector: several cells meet the star in two pieces
    assert!(cells.iter().all(|c| c.area > 0.0));
    assert!(clip_voronoi_2d(&star, &[]).unwrap().is_empty());
}

#[test]
fn non_convex_cell_in_several_pieces() {
    // a comb: base [0,7] x [0,1], four teeth up to y = 3; the bisector y = 2.25 of the two
    // sites cuts all four teeth, so the upper site's cell meets the comb in four pieces
    let v: Vec<DVec2> = [
        (0, 0),
        (7, 0),
        (7, 3),
        (6, 3),
        (6, 1),
        (5, 1),
        (5, 3),
        (4, 3),
        (4, 1),
        (3, 1),
        (3, 3),
        (2, 3),
        (2, 1),
        (1, 1),
        (1, 3),
        (0, 3),
    ]
    .iter()
    .map(|&(x, y)| DVec2::new(x as f64, y as f64))
    .collect();
    let poly = Polygon::new(v).unwrap();
    let sites = vec![DVec2::new(3.5, 0.5), DVec2::new(3.5, 4.0)];
    let cells = check_all(&poly, &sites);
    compare_with_oracle(&poly, &sites, &cells, 1e-12);
    assert_eq!(cells[1].loops.len(), 4, "loops: {:?}", cells[1].loops);
    assert!((cells[1].area - 4.0 * 0.75).abs() < 1e-14);
    assert_eq!(cells[0].loops.len(), 1);
}

#[test]
fn duplicate_sites_later_copy_empty() {
    let sq = Polygon::square(2.0);
    let mut sites = sites_inside(&sq, 50, 5);
    sites.push(sites[3]);
    sites.insert(0, sites[10]);
    sites.push(DVec2::new(-0.0, 0.0));
    sites.push(DVec2::new(0.0, -0.0));
    let cells = check_all(&sq, &sites);
    assert!(cells[0].area > 0.0);
    assert_eq!(cells[11].area, 0.0, "later copy of site 0");
    assert!(cells[11].g.is_nan());
    assert!(cells[11].loops.is_empty());
    assert!(cells[4].area > 0.0);
    assert_eq!(cells[51].area, 0.0);
    let n = sites.len();
    assert!(cells[n - 2].area > 0.0);
    assert_eq!(cells[n - 1].area, 0.0, "-0.0 and 0.0 are one point");
    compare_with_oracle(&sq, &sites, &cells, 1e-12);
}

#[test]
fn collinear_sites() {
    let star = thesis_star();
    // horizontal line of sites: strips
    let sites: Vec<DVec2> = (0..9)
        .map(|k| DVec2::new(-1.0 + 0.25 * k as f64, 0.1))
        .collect();
    let cells = check_all(&star, &sites);
    compare_with_oracle(&star, &sites, &cells, 1e-12);
    // two sites
    let cells = check_all(&star, &sites[3..5]);
    compare_with_oracle(&star, &sites[3..5], &cells, 1e-12);
    // diagonal line, some outside
    let sites: Vec<DVec2> = (0..7)
        .map(|k| DVec2::splat(-1.5 + 0.5 * k as f64))
        .collect();
    let cells = check_all(&star, &sites);
    compare_with_oracle(&star, &sites, &cells, 1e-12);
}

#[test]
fn sites_on_polygon_vertices_and_edges() {
    for poly in [thesis_star(), Polygon::square(2.0)] {
        let m = poly.vertices.len();
        let mut sites = poly.vertices.clone();
        for i in 0..m {
            let (a, b) = (poly.vertices[i], poly.vertices[(i + 1) % m]);
            sites.push((a + b) * 0.5);
            sites.push(a + (b - a) * 0.25);
        }
        sites.extend(sites_inside(&poly, 60, 9));
        let cells = check_all(&poly, &sites);
        compare_with_oracle(&poly, &sites, &cells, 1e-12);
        for c in &cells[..m] {
            assert!(c.boundary && c.area > 0.0);
        }
    }
}

// ---------------------------------------------------------------- lattices (degenerate)

fn square_lattice(lo: i32, hi: i32, offset: f64) -> Vec<DVec2> {
    let mut s = Vec::new();
    for j in lo..hi {
        for i in lo..hi {
            s.push(DVec2::new(i as f64 + offset, j as f64 + offset));
        }
    }
    s
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon {
    Polygon::new(vec![
        DVec2::new(x0, y0),
        DVec2::new(x1, y0),
        DVec2::new(x1, y1),
        DVec2::new(x0, y1),
    ])
    .unwrap()
}

fn assert_unit_square(c: &Cell2, site: DVec2) {
    assert!((c.area - 1.0).abs() < 1e-12, "site {site}: area {}", c.area);
    assert!(
        (c.centroid - site).length() < 1e-12,
        "site {site}: {}",
        c.centroid
    );
    let i = DMat2::from_diagonal(DVec2::splat(1.0 / 12.0));
    assert!(mat_err(c.second, i) < 1e-12, "site {site}: {:?}", c.second);
    assert!((c.g - 1.0 / 12.0).abs() < 1e-12);
}

/// Sites at cell centres `(i + 1/2, j + 1/2)` of `[0, k]^2`: every Voronoi vertex has degree 4
/// (co-circular sites); the polygon is the union of the cells.
#[test]
fn square_lattice_gives_unit_squares() {
    let k = 12;
    let poly = rect(0.0, 0.0, k as f64, k as f64);
    let sites = square_lattice(0, k, 0.5);
    let cells = check_all(&poly, &sites);
    for (c, &s) in cells.iter().zip(&sites) {
        assert_unit_square(c, s);
        let on_side = s.x < 1.0 || s.y < 1.0 || s.x > k as f64 - 1.0 || s.y > k as f64 - 1.0;
        assert_eq!(c.boundary, on_side, "site {s}");
    }
}

/// Degenerate version: a ring of sites outside too, so the polygon's sides lie *on* bisectors
/// and pass exactly through Voronoi vertices, its corners *are* Voronoi vertices.
#[test]
fn square_lattice_sides_on_bisectors() {
    let k = 10;
    let poly = rect(0.0, 0.0, k as f64, k as f64);
    let sites = square_lattice(-2, k + 2, 0.5);
    let cells = check_all(&poly, &sites);
    for (c, &s) in cells.iter().zip(&sites) {
        if poly.contains(s) {
            assert_unit_square(c, s);
        } else {
            assert!(c.area.abs() < 1e-12, "outside site {s}: area {}", c.area);
        }
    }
    // the same with sites on integer points and the polygon on the half-integer lines
    let poly = rect(-0.5, -0.5, k as f64 - 0.5, k as f64 - 0.5);
    let sites = square_lattice(-2, k + 2, 0.0);
    let cells = check_all(&poly, &sites);
    for (c, &s) in cells.iter().zip(&sites) {
        if poly.contains(s) {
            assert_unit_square(c, s);
        } else {
            assert!(c.area.abs() < 1e-12);
        }
    }
}

/// A diamond whose edges run along diagonals through Voronoi vertices (degree 4) of the square
/// lattice: every cell is cut exactly in half or kept whole.
#[test]
fn diamond_through_voronoi_vertices() {
    let k = 8.0;
    let h = k / 2.0;
    let poly = Polygon::new(vec![
        DVec2::new(h, 0.0),
        DVec2::new(k, h),
        DVec2::new(h, k),
        DVec2::new(0.0, h),
    ])
    .unwrap();
    let sites = square_lattice(-1, k as i32 + 1, 0.5);
    let cells = check_all(&poly, &sites);
    assert!((total_area(&cells) - k * k / 2.0).abs() < 1e-12);
    let mut halves = 0;
    for (c, s) in cells.iter().zip(&sites) {
        let ok = [0.0, 0.5, 1.0].iter().any(|&a| (c.area - a).abs() < 1e-12);
        assert!(ok, "site {s}: area {}", c.area);
        if (c.area - 0.5).abs() < 1e-12 {
            halves += 1;
            assert_eq!(c.loops.len(), 1);
            assert_eq!(c.loops[0].len(), 3, "a half square is a triangle");
        }
    }
    assert_eq!(halves, 2 * k as usize);
    compare_with_oracle(&poly, &sites, &cells, 1e-12);
}

/// Hexagonal lattice: cells away from the boundary are regular hexagons, `G = G_2`.
#[test]
fn hexagonal_lattice_interior_is_g2() {
    let star = thesis_star();
    let h = 0.04;
    let mut sites = Vec::new();
    for j in -30..30 {
        for i in -30..30 {
            let x = (i as f64 + 0.5 * (j & 1) as f64) * h;
            let y = j as f64 * h * 3f64.sqrt() / 2.0;
            sites.push(DVec2::new(x, y));
        }
    }
    let cells = check_all(&star, &sites);
    let mut interior = 0;
    for c in &cells {
        if !c.boundary && c.area > 0.0 {
            interior += 1;
            assert!((c.g - G2_HEXAGON).abs() < 1e-12, "G = {}", c.g);
            let hex_area = h * h * 3f64.sqrt() / 2.0;
            assert!(rel(c.area, hex_area) < 1e-12);
        }
    }
    assert!(interior > 100, "{interior}");
}

/// The result does not depend on the number of threads (bit for bit).
#[test]
fn independent_of_thread_count() {
    let star = thesis_star();
    let sites = sites_around(&star, 3000, 0.1, 31);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| clip_voronoi_2d(&star, &sites).unwrap());
    let many = rayon::ThreadPoolBuilder::new()
        .num_threads(4)
        .build()
        .unwrap()
        .install(|| clip_voronoi_2d(&star, &sites).unwrap());
    assert_eq!(one.len(), many.len());
    for (a, b) in one.iter().zip(&many) {
        assert_eq!(a.area.to_bits(), b.area.to_bits());
        assert_eq!(a.g.to_bits(), b.g.to_bits());
        assert_eq!(a.centroid, b.centroid);
        assert_eq!(a.second, b.second);
        assert_eq!(a.loops, b.loops);
        assert_eq!(a.boundary, b.boundary);
    }
}

/// Scale invariance down to the ends of the admissible range: no overflow or underflow in
/// the filters, the exact stages or the constructions.
#[test]
fn extreme_scales() {
    let star = thesis_star();
    let sites = sites_around(&star, 500, 0.2, 41);
    let base = clip_voronoi_2d(&star, &sites).unwrap();
    // powers of two: the scaled problem is the same problem, bit for bit in exact arithmetic
    for scale in [2f64.powi(-60), 2f64.powi(100)] {
        let poly = Polygon::new(star.vertices.iter().map(|&v| v * scale).collect()).unwrap();
        let s: Vec<DVec2> = sites.iter().map(|&p| p * scale).collect();
        let cells = clip_voronoi_2d(&poly, &s).unwrap();
        assert!(
            rel(total_area(&cells), poly.area()) < 1e-12,
            "scale {scale}"
        );
        for (a, b) in cells.iter().zip(&base) {
            assert!(
                (a.area / (scale * scale) - b.area).abs() < 1e-13,
                "scale {scale}"
            );
            assert_eq!(a.loops.len(), b.loops.len());
            if b.area > 1e-9 {
                assert!((a.g - b.g).abs() < 1e-10);
            }
        }
    }
}

/// A polygon with many vertices (a fine 20000-gon approximating a disc) and few sites:
/// boundary work is linear in the polygon size.
#[test]
fn many_polygon_vertices() {
    let m = 20_000;
    let v: Vec<DVec2> = (0..m)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / m as f64;
            DVec2::new(a.cos(), a.sin())
        })
        .collect();
    let poly = Polygon::new(v).unwrap();
    let sites = sites_inside(&poly, 1000, 43);
    let t = Instant::now();
    let cells = check_all(&poly, &sites);
    println!(
        "20000-gon, 1000 sites: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    let chain_vertices: usize = cells.iter().flat_map(|c| &c.loops).map(|l| l.len()).sum();
    assert!(chain_vertices >= m);
}

// ---------------------------------------------------------------- timing

#[test]
fn timing_star() {
    let star = thesis_star();
    for n in [10_000usize, 100_000] {
        let sites = sites_inside(&star, n, 21);
        let t = Instant::now();
        let cells = clip_voronoi_2d(&star, &sites).unwrap();
        let dt = t.elapsed();
        println!(
            "clip_voronoi_2d, star, {n} random sites: {:.1} ms ({} threads)",
            dt.as_secs_f64() * 1e3,
            rayon::current_num_threads()
        );
        assert!(rel(total_area(&cells), star.area()) < 1e-12);
    }
}

// ---------------------------------------------------------------- proptest

/// A random star-shaped (about the origin), generally non-convex polygon.
fn arb_star_shaped() -> impl Strategy<Value = Polygon> {
    prop::collection::vec((0.0..1.0f64, 0.1..1.0f64), 3..40).prop_filter_map(
        "valid polygon",
        |mut v| {
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-3);
            let pts: Vec<DVec2> = v
                .iter()
                .map(|&(t, r)| {
                    let a = t * std::f64::consts::TAU;
                    DVec2::new(a.cos(), a.sin()) * r
                })
                .collect();
            Polygon::new(pts).ok()
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn prop_areas_sum_to_polygon_area(poly in arb_star_shaped(), n in 1usize..300, seed in any::<u64>(),
                                      grow in 0.0..0.5f64, lattice in any::<bool>()) {
        let mut sites = sites_around(&poly, n, grow, seed);
        if lattice {
            // snap to a coarse dyadic grid: many exact degeneracies (co-circular, collinear,
            // sites and bisectors through polygon vertices is rarer but possible)
            for s in &mut sites {
                *s = (*s * 8.0).round() / 8.0;
            }
            // polygon vertices as sites too
            sites.extend(poly.vertices.iter().take(5));
        }
        let cells = clip_voronoi_2d(&poly, &sites).unwrap();
        let a = total_area(&cells);
        prop_assert!(rel(a, poly.area()) < 1e-12, "area sum {} vs {}", a, poly.area());
        for c in &cells {
            check_cell_against_loops(c, 2.0);
        }
        if n <= 60 {
            compare_with_oracle(&poly, &sites, &cells, 1e-11);
        }
    }

    /// Grid polygons and grid sites (dyadic, on a common lattice): polygon vertices on
    /// bisectors and at Voronoi vertices, edges along bisectors and through Voronoi vertices,
    /// sites on the boundary, co-circular and collinear sites, all at once.
    #[test]
    fn prop_degenerate_grid_polygons(poly in arb_star_shaped(), n in 1usize..150, seed in any::<u64>(),
                                     mode in 0usize..4) {
        let (pgrid, sgrid, off) = [(4.0, 8.0, 1.0 / 16.0), (16.0, 8.0, 0.0), (4.0, 4.0, 0.0), (8.0, 8.0, 1.0 / 16.0)][mode];
        let snapped: Vec<DVec2> = poly.vertices.iter().map(|&v| (v * pgrid).round() / pgrid).collect();
        let Ok(poly) = Polygon::new(snapped) else { return Ok(()); };
        let mut sites = sites_around(&poly, n, 0.3, seed);
        for s in &mut sites {
            *s = (*s * sgrid).round() / sgrid + DVec2::splat(off);
        }
        let cells = clip_voronoi_2d(&poly, &sites).unwrap();
        let a = total_area(&cells);
        prop_assert!(rel(a, poly.area()) < 1e-12, "area sum {} vs {}", a, poly.area());
        for c in &cells {
            check_cell_against_loops(c, 2.0);
        }
        if n <= 50 {
            compare_with_oracle(&poly, &sites, &cells, 1e-11);
        }
    }
}

#[test]
fn polygon_sampling_is_uniform_inside_and_reproducible() {
    use voronoi_clip::clip2::Polygon;
    let star = Polygon::star(5, 1.0, 0.382);
    let a = star.sample(20_000, 3);
    assert_eq!(a.len(), 20_000);
    assert!(a.iter().all(|&p| star.contains(p)));
    assert_eq!(a, star.sample(20_000, 3));
    assert_ne!(a, star.sample(20_000, 4));
    // uniform: the fraction in the inner pentagon-ish disc of radius 0.3 matches its area share
    let inner = a.iter().filter(|p| p.length() < 0.3).count() as f64 / a.len() as f64;
    let expect = std::f64::consts::PI * 0.09 / star.area().abs();
    assert!((inner - expect).abs() < 0.02, "{inner} vs {expect}");
}
