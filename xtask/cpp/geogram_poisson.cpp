// Kazhdan's screened Poisson surface reconstruction, as geogram wraps it
// (GEO::PoissonReconstruction, its default parameters), the peer of crates/poisson.
//
//   geogram_poisson POINTS.ply DEPTH OUT.obj
//
// Reads the oriented points of POINTS.ply (vertex properties x y z nx ny nz, float or double,
// ascii or binary_little_endian), stores them in a GEO::Mesh with the 3-double vertex attribute
// "normal", runs PoissonReconstruction::reconstruct with set_depth(DEPTH), writes the surface as
// OBJ and prints one JSON line: {"seconds":..,"vertices":..,"facets":..,"points":..}
// (the seconds are those of `reconstruct` alone, reading and writing excluded).
//
// Build: `cargo xtask bench poisson` compiles it into bench-out/ (see xtask/src/bench_poisson.rs).

#include <geogram/basic/attributes.h>
#include <geogram/basic/command_line.h>
#include <geogram/basic/command_line_args.h>
#include <geogram/basic/common.h>
#include <geogram/basic/logger.h>
#include <geogram/mesh/mesh.h>
#include <geogram/third_party/PoissonRecon/poisson_geogram.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Property {
    std::string name;
    int bytes; // 4 (float) or 8 (double)
};

bool read_ply(const char* path, std::vector<double>& xyz, std::vector<double>& nrm) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::string line;
    bool binary = false;
    long count = -1;
    bool in_vertex = false;
    std::vector<Property> props;
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::istringstream ls(line);
        std::string word;
        ls >> word;
        if (word == "format") {
            std::string f;
            ls >> f;
            binary = (f == "binary_little_endian");
            if (!binary && f != "ascii") return false;
        } else if (word == "element") {
            std::string what;
            long n;
            ls >> what >> n;
            in_vertex = (what == "vertex");
            if (in_vertex) count = n;
        } else if (word == "property" && in_vertex) {
            std::string type, name;
            ls >> type >> name;
            int bytes = (type == "double" || type == "float64") ? 8 : 4;
            props.push_back({name, bytes});
        } else if (word == "end_header") {
            break;
        }
    }
    if (count < 0) return false;
    int idx[6];
    const char* names[6] = {"x", "y", "z", "nx", "ny", "nz"};
    for (int k = 0; k < 6; ++k) {
        idx[k] = -1;
        for (std::size_t p = 0; p < props.size(); ++p)
            if (props[p].name == names[k]) idx[k] = int(p);
        if (idx[k] < 0) return false;
    }
    xyz.resize(3 * count);
    nrm.resize(3 * count);
    std::vector<double> v(props.size());
    for (long i = 0; i < count; ++i) {
        for (std::size_t p = 0; p < props.size(); ++p) {
            if (binary) {
                if (props[p].bytes == 8) {
                    double d;
                    in.read(reinterpret_cast<char*>(&d), 8);
                    v[p] = d;
                } else {
                    float f;
                    in.read(reinterpret_cast<char*>(&f), 4);
                    v[p] = f;
                }
            } else {
                in >> v[p];
            }
        }
        if (!in) return false;
        for (int k = 0; k < 3; ++k) {
            xyz[3 * i + k] = v[idx[k]];
            nrm[3 * i + k] = v[idx[3 + k]];
        }
    }
    return true;
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 4) {
        std::fprintf(stderr, "usage: %s POINTS.ply DEPTH OUT.obj\n", argv[0]);
        return 2;
    }
    GEO::initialize();
    GEO::CmdLine::import_arg_group("standard");
    GEO::Logger::instance()->set_quiet(true);

    std::vector<double> xyz, nrm;
    if (!read_ply(argv[1], xyz, nrm)) {
        std::fprintf(stderr, "cannot read the oriented points of %s\n", argv[1]);
        return 1;
    }
    const GEO::index_t n = GEO::index_t(xyz.size() / 3);
    GEO::Mesh points;
    points.vertices.set_dimension(3);
    points.vertices.create_vertices(n);
    GEO::Attribute<double> normal;
    normal.create_vector_attribute(points.vertices.attributes(), "normal", 3);
    for (GEO::index_t i = 0; i < n; ++i) {
        for (GEO::index_t k = 0; k < 3; ++k) {
            points.vertices.point_ptr(i)[k] = xyz[3 * i + k];
            normal[3 * i + k] = nrm[3 * i + k];
        }
    }

    GEO::Mesh surface;
    GEO::PoissonReconstruction poisson;
    poisson.set_depth(GEO::index_t(std::atoi(argv[2])));
    const auto t0 = std::chrono::steady_clock::now();
    poisson.reconstruct(&points, &surface);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    std::FILE* out = std::fopen(argv[3], "w");
    if (!out) {
        std::fprintf(stderr, "cannot write %s\n", argv[3]);
        return 1;
    }
    for (GEO::index_t v = 0; v < surface.vertices.nb(); ++v) {
        const double* p = surface.vertices.point_ptr(v);
        std::fprintf(out, "v %.17g %.17g %.17g\n", p[0], p[1], p[2]);
    }
    GEO::index_t triangles = 0;
    for (GEO::index_t f = 0; f < surface.facets.nb(); ++f) {
        const GEO::index_t nv = surface.facets.nb_vertices(f);
        // Fan-triangulate polygons (the wrapper asks for triangles; this is only a guard).
        for (GEO::index_t k = 1; k + 1 < nv; ++k) {
            std::fprintf(out, "f %u %u %u\n", surface.facets.vertex(f, 0) + 1,
                         surface.facets.vertex(f, k) + 1, surface.facets.vertex(f, k + 1) + 1);
            ++triangles;
        }
    }
    std::fclose(out);
    std::printf(
        "{\"seconds\":%.6f,\"vertices\":%u,\"facets\":%u,\"points\":%u,"
        "\"box_origin\":[%.17g,%.17g,%.17g],\"box_edge\":%.17g}\n",
        seconds, surface.vertices.nb(), triangles, n, poisson.box_origin().x,
        poisson.box_origin().y, poisson.box_origin().z, poisson.box_edge_length());
    return 0;
}
