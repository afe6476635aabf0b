// CGAL Mesh_3 Delaunay refinement of an implicit shape, then exactly N (default 10) Lloyd
// iterations, exported for the chapter 5 comparison of the thesis ("CGAL (10 it.)", 5.3.1.1).
//
// Same pipeline and criteria as /work/shared/anchors/cgal_mesh3.cpp: make_mesh_3 with
// no_perturb()/no_exude(), then lloyd_optimize_mesh_3(max_iteration_number = N, convergence = 0,
// freeze_bound = 0, time_limit = 0) so that all N iterations run. Sequential, Epick kernel.
//
// Usage:
//   cgal_mesh3_export SHAPE [SHAPE ARGS] --cell-size S --out FILE [options]
// Shapes (f < 0 inside):
//   sphere R            |x| - R
//   torus R r           |(sqrt(x^2+y^2) - R, z)| - r   (about the z axis)
//   box hx hy hz        signed distance of the box [-h, h] (edges get rounded: no feature
//                       protection)
//   grid FILE           trilinear interpolation of a scalar grid; FILE (little endian):
//                       u64 nx, ny, nz; f64 ox, oy, oz (the corner sample (0,0,0)); f64 dx, dy,
//                       dz (spacings); then nx*ny*nz f64 values, x fastest (index i + nx*(j +
//                       ny*k)). Outside the grid the value is positive. nx, ny, nz >= 2.
// Options:
//   --cell-size S        cell_size criterion (required, > 0)
//   --facet-size F       default S (as the anchor)
//   --facet-distance D   default S / 10 (as the anchor)
//   --facet-angle A      default 30
//   --radius-edge B      cell_radius_edge_ratio, default 3
//   --lloyd N            Lloyd iterations, default 10 (0: none)
//   --seed K             CGAL default random seed, default 0
//   --out FILE           output path (required)
//
// Output (text, one record a line):
//   cgal_mesh3_export 1
//   cgal_version <CGAL_VERSION_STR>
//   refine_s <wall seconds of make_mesh_3>
//   lloyd_s <wall seconds of lloyd_optimize_mesh_3>
//   lloyd_rc <Mesh_optimization_return_code>
//   facets_in_complex <number of CGAL surface facets, for information>
//   vertices N        then N lines "x y z" (%.17g): the vertices used by complex cells
//   tets M            then M lines "a b c d": the cells in the complex, positively oriented
//                     (CGAL::orientation, i.e. det(b-a, c-a, d-a) > 0), indices into the vertices
//   boundary K        then K lines "a b c": the faces of complex cells whose neighbour is not
//                     in the complex, counter-clockwise seen from outside
//   end
// and on stdout one line "RESULT cgal_mesh3_export shape=... tets=... refine_s=... lloyd_s=...".
// Exit status 2 with a message on bad arguments, 1 on other failures.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/make_mesh_3.h>
#include <CGAL/lloyd_optimize_mesh_3.h>
#include <CGAL/version.h>

#include <algorithm>
#include <array>
#include <memory>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

typedef CGAL::Exact_predicates_inexact_constructions_kernel K;
typedef K::FT FT;
typedef K::Point_3 Point;
typedef CGAL::Labeled_mesh_domain_3<K> Mesh_domain;
typedef CGAL::Sequential_tag Concurrency_tag;
typedef CGAL::Mesh_triangulation_3<Mesh_domain, CGAL::Default, Concurrency_tag>::type Tr;
typedef CGAL::Mesh_complex_3_in_triangulation_3<Tr> C3t3;
typedef CGAL::Mesh_criteria_3<Tr> Mesh_criteria;

static double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

[[noreturn]] static void usage(const char* why) {
  std::fprintf(stderr,
               "error: %s\n"
               "usage: cgal_mesh3_export sphere R | torus R r | box hx hy hz | grid FILE\n"
               "         --cell-size S --out FILE [--facet-size F] [--facet-distance D]\n"
               "         [--facet-angle A] [--radius-edge B] [--lloyd N] [--seed K]\n",
               why);
  std::exit(2);
}

static double num(const char* s, const char* what) {
  char* end = nullptr;
  double v = std::strtod(s, &end);
  if (end == s || *end != '\0' || !std::isfinite(v)) {
    std::string m = std::string("not a number for ") + what + ": '" + s + "'";
    usage(m.c_str());
  }
  return v;
}

static double positive(const char* s, const char* what) {
  double v = num(s, what);
  if (!(v > 0)) {
    std::string m = std::string(what) + " must be > 0, got '" + s + "'";
    usage(m.c_str());
  }
  return v;
}

struct Grid {
  uint64_t n[3];
  double o[3], d[3];
  std::vector<double> v;
  double at(uint64_t i, uint64_t j, uint64_t k) const { return v[i + n[0] * (j + n[1] * k)]; }
  double operator()(const Point& p) const {
    double q[3] = {CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())};
    double outside = 0, t[3];
    uint64_t c[3];
    for (int a = 0; a < 3; ++a) {
      double u = (q[a] - o[a]) / d[a];
      double hi = double(n[a] - 1);
      if (u < 0) { outside += -u * d[a]; u = 0; }
      if (u > hi) { outside += (u - hi) * d[a]; u = hi; }
      uint64_t i = std::min<uint64_t>(uint64_t(u), n[a] - 2);
      c[a] = i;
      t[a] = u - double(i);
    }
    double r = 0;
    for (int dz = 0; dz < 2; ++dz)
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          double w = (dx ? t[0] : 1 - t[0]) * (dy ? t[1] : 1 - t[1]) * (dz ? t[2] : 1 - t[2]);
          if (w != 0) r += w * at(c[0] + dx, c[1] + dy, c[2] + dz);
        }
    if (outside > 0) return std::max(r, 0.0) + outside;
    return r;
  }
};

static Grid read_grid(const char* path) {
  Grid g;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::string m = std::string("cannot open grid file '") + path + "'";
    usage(m.c_str());
  }
  in.read(reinterpret_cast<char*>(g.n), sizeof g.n);
  in.read(reinterpret_cast<char*>(g.o), sizeof g.o);
  in.read(reinterpret_cast<char*>(g.d), sizeof g.d);
  if (!in) usage("grid file: truncated header (u64 nx ny nz, f64 origin[3], f64 spacing[3])");
  for (int a = 0; a < 3; ++a) {
    if (g.n[a] < 2 || g.n[a] > (1u << 20)) usage("grid file: each of nx, ny, nz must be in [2, 2^20]");
    if (!(g.d[a] > 0) || !std::isfinite(g.o[a])) usage("grid file: spacings must be > 0, origin finite");
  }
  uint64_t count = g.n[0] * g.n[1] * g.n[2];
  if (count > (uint64_t(1) << 31)) usage("grid file: more than 2^31 values");
  g.v.resize(count);
  in.read(reinterpret_cast<char*>(g.v.data()), std::streamsize(count * sizeof(double)));
  if (!in) usage("grid file: fewer values than nx*ny*nz");
  char extra;
  if (in.read(&extra, 1)) usage("grid file: more bytes than the header announces");
  for (double x : g.v)
    if (!std::isfinite(x)) usage("grid file: non-finite value");
  return g;
}

int main(int argc, char** argv) {
  using namespace CGAL::parameters;
  if (argc < 2) usage("no shape");
  std::string shape = argv[1];
  int i = 2;
  auto need = [&](int k) {
    if (i + k > argc) {
      std::string m = shape + " needs " + std::to_string(k) + " argument(s)";
      usage(m.c_str());
    }
  };
  std::function<FT(const Point&)> fn;
  Point center(0, 0, 0);
  double radius = 0;  // of the bounding sphere
  if (shape == "sphere") {
    need(1);
    double R = positive(argv[i++], "sphere R");
    fn = [R](const Point& p) {
      return FT(std::sqrt(p.x() * p.x() + p.y() * p.y() + p.z() * p.z()) - R);
    };
    radius = 2 * R;  // the anchor's bounding sphere (radius 2 for R = 1)
  } else if (shape == "torus") {
    need(2);
    double R = positive(argv[i++], "torus R");
    double r = positive(argv[i++], "torus r");
    if (!(r < R)) usage("torus needs r < R");
    fn = [R, r](const Point& p) {
      double q = std::sqrt(p.x() * p.x() + p.y() * p.y()) - R;
      return FT(std::sqrt(q * q + p.z() * p.z()) - r);
    };
    radius = (R + r) / 0.7;  // the anchor's bounding sphere (radius 2 for R = 1, r = 0.4)
  } else if (shape == "box") {
    need(3);
    double h[3];
    for (int a = 0; a < 3; ++a) h[a] = positive(argv[i++], "box half side");
    fn = [h](const Point& p) {
      double q[3] = {std::abs(p.x()) - h[0], std::abs(p.y()) - h[1], std::abs(p.z()) - h[2]};
      double out = 0, in = std::max(q[0], std::max(q[1], q[2]));
      for (double x : q) out += std::max(x, 0.0) * std::max(x, 0.0);
      return FT(std::sqrt(out) + std::min(in, 0.0));
    };
    radius = 1.2 * std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
  } else if (shape == "grid") {
    need(1);
    auto g = std::make_shared<Grid>(read_grid(argv[i++]));
    double c[3], e2 = 0;
    for (int a = 0; a < 3; ++a) {
      double ext = g->d[a] * double(g->n[a] - 1);
      c[a] = g->o[a] + 0.5 * ext;
      e2 += 0.25 * ext * ext;
    }
    center = Point(c[0], c[1], c[2]);
    radius = 1.05 * std::sqrt(e2);
    fn = [g](const Point& p) { return FT((*g)(p)); };
  } else {
    std::string m = "unknown shape '" + shape + "' (sphere, torus, box, grid)";
    usage(m.c_str());
  }

  double cell_size = -1, facet_size = -1, facet_distance = -1, facet_angle = 30, radius_edge = 3;
  long lloyd = 10;
  long seed = 0;
  std::string out;
  for (; i < argc; ++i) {
    std::string a = argv[i];
    auto val = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::string m = a + " needs a value";
        usage(m.c_str());
      }
      return argv[++i];
    };
    if (a == "--cell-size") cell_size = positive(val(), "--cell-size");
    else if (a == "--facet-size") facet_size = positive(val(), "--facet-size");
    else if (a == "--facet-distance") facet_distance = positive(val(), "--facet-distance");
    else if (a == "--facet-angle") {
      facet_angle = positive(val(), "--facet-angle");
      if (facet_angle > 30) usage("--facet-angle must be <= 30 (CGAL's termination bound)");
    } else if (a == "--radius-edge") {
      radius_edge = positive(val(), "--radius-edge");
      if (radius_edge < 2) usage("--radius-edge must be >= 2 (CGAL's termination bound)");
    } else if (a == "--lloyd") {
      double v = num(val(), "--lloyd");
      if (v < 0 || v != std::floor(v) || v > 1e6) usage("--lloyd must be a whole number >= 0");
      lloyd = long(v);
    } else if (a == "--seed") {
      double v = num(val(), "--seed");
      if (v < 0 || v != std::floor(v) || v > 2147483647.0) usage("--seed must be a whole number >= 0");
      seed = long(v);
    } else if (a == "--out") out = val();
    else {
      std::string m = "unexpected argument '" + a + "'";
      usage(m.c_str());
    }
  }
  if (cell_size <= 0) usage("--cell-size is required");
  if (out.empty()) usage("--out is required");
  if (facet_size <= 0) facet_size = cell_size;
  if (facet_distance <= 0) facet_distance = cell_size / 10;

  Mesh_domain domain =
      Mesh_domain::create_implicit_mesh_domain(fn, K::Sphere_3(center, K::FT(radius * radius)));
  const double fa = facet_angle, fs = facet_size, fd = facet_distance, re = radius_edge,
               cs = cell_size;
  Mesh_criteria criteria(CGAL::parameters::facet_angle = fa, CGAL::parameters::facet_size = fs,
                         CGAL::parameters::facet_distance = fd,
                         CGAL::parameters::cell_radius_edge_ratio = re,
                         CGAL::parameters::cell_size = cs);

  CGAL::get_default_random() = CGAL::Random(int(seed));
  double t0 = now();
  C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, no_perturb(), no_exude());
  double t1 = now();
  int rc = -1;
  double t2 = now();
  if (lloyd > 0) {
    CGAL::Mesh_optimization_return_code r = CGAL::lloyd_optimize_mesh_3(
        c3t3, domain, max_iteration_number = int(lloyd), convergence = 0, freeze_bound = 0,
        time_limit = 0);
    rc = int(r);
  }
  double t3 = now();

  // Vertices of complex cells, numbered in order of first use.
  typedef Tr::Vertex_handle Vh;
  std::unordered_map<Vh, uint32_t> index;
  std::vector<Point> verts;
  std::vector<std::array<uint32_t, 4>> tets;
  std::vector<std::array<uint32_t, 3>> tris;
  auto id = [&](Vh v) {
    auto it = index.find(v);
    if (it != index.end()) return it->second;
    uint32_t k = uint32_t(verts.size());
    index.emplace(v, k);
    verts.push_back(v->point().point());
    return k;
  };
  // CGAL's cells are positively oriented; checked with the exact predicate anyway. The face
  // opposite vertex f of a positive tetrahedron (v0 v1 v2 v3), counter-clockwise from outside.
  static const int face[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  size_t flipped = 0, flat = 0;
  for (auto c = c3t3.cells_in_complex_begin(); c != c3t3.cells_in_complex_end(); ++c) {
    std::array<uint32_t, 4> t;
    for (int k = 0; k < 4; ++k) t[k] = id(c->vertex(k));
    CGAL::Orientation o = CGAL::orientation(verts[t[0]], verts[t[1]], verts[t[2]], verts[t[3]]);
    bool negative = o == CGAL::NEGATIVE;
    if (o == CGAL::COPLANAR) ++flat;
    for (int f = 0; f < 4; ++f) {
      if (c3t3.is_in_complex(c->neighbor(f))) continue;
      std::array<uint32_t, 3> tri = {t[face[f][0]], t[face[f][1]], t[face[f][2]]};
      if (negative) std::swap(tri[1], tri[2]);
      tris.push_back(tri);
    }
    if (negative) {
      std::swap(t[2], t[3]);
      ++flipped;
    }
    tets.push_back(t);
  }
  if (flat) std::fprintf(stderr, "note: %zu complex cells are flat (orientation 0)\n", flat);
  if (flipped)
    std::fprintf(stderr, "note: %zu complex cells were negatively oriented (reordered)\n", flipped);

  FILE* f = std::fopen(out.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "error: cannot write '%s'\n", out.c_str());
    return 1;
  }
  std::fprintf(f, "cgal_mesh3_export 1\ncgal_version %s\nrefine_s %.9g\nlloyd_s %.9g\nlloyd_rc %d\n",
               CGAL_VERSION_STR, t1 - t0, t3 - t2, rc);
  std::fprintf(f, "facets_in_complex %zu\n", size_t(c3t3.number_of_facets_in_complex()));
  std::fprintf(f, "vertices %zu\n", verts.size());
  for (const Point& p : verts)
    std::fprintf(f, "%.17g %.17g %.17g\n", CGAL::to_double(p.x()), CGAL::to_double(p.y()),
                 CGAL::to_double(p.z()));
  std::fprintf(f, "tets %zu\n", tets.size());
  for (auto& t : tets) std::fprintf(f, "%u %u %u %u\n", t[0], t[1], t[2], t[3]);
  std::fprintf(f, "boundary %zu\n", tris.size());
  for (auto& t : tris) std::fprintf(f, "%u %u %u\n", t[0], t[1], t[2]);
  std::fprintf(f, "end\n");
  if (std::fclose(f) != 0) {
    std::fprintf(stderr, "error: writing '%s' failed\n", out.c_str());
    return 1;
  }
  std::printf(
      "RESULT cgal_mesh3_export shape=%s cell_size=%g facet_size=%g facet_distance=%g "
      "vertices=%zu tets=%zu boundary=%zu facets_in_complex=%zu refine_s=%.4f lloyd_s=%.4f "
      "lloyd_it=%ld rc=%d\n",
      shape.c_str(), cell_size, facet_size, facet_distance, verts.size(), tets.size(), tris.size(),
      size_t(c3t3.number_of_facets_in_complex()), t1 - t0, t3 - t2, lloyd, rc);
  return 0;
}
