// geogram's volumetric CVT on a closed mesh, every iterate recorded (issue 20, item 1).
//
//   geogram_cvt MESH N SEED LLOYD NEWTON OUT.bin [THREADS]
//
// Loads MESH, tetrahedralises it with geogram's own mesh_tetrahedralize (TetGen, as geogram's
// users do: no preprocessing, refined to its default quality 2; 9,295 tets for
// ../shared/anchors/ball-icosphere4.obj, the mesh of issue 20's measurements), samples N random sites in it (seed SEED), runs
// LLOYD Lloyd iterations then NEWTON L-BFGS ("Newton") iterations with 7 pairs, the default of
// geogram's `vorpalite`, in the volumetric mode. Every iterate (the initial sampling included)
// goes to OUT.bin: little-endian, a header `u64 n`, then per iterate `u64 iteration`,
// `f64 seconds` (since the start of the sampling, recording excluded), `3 n f64` sites.
// One line of JSON on stdout: tets, sites, iterates, L-BFGS energy evaluations, total seconds.
//
// Build: see ../shared/anchors/README.md (geogram section) and `cargo xtask bench cvt`.

#include <geogram/basic/command_line.h>
#include <geogram/basic/command_line_args.h>
#include <geogram/basic/common.h>
#include <geogram/basic/logger.h>
#include <geogram/basic/numeric.h>
#include <geogram/basic/process.h>
#include <geogram/mesh/mesh.h>
#include <geogram/mesh/mesh_io.h>
#include <geogram/mesh/mesh_tetrahedralize.h>
#include <geogram/voronoi/CVT.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

// A CVT that copies its sites at every iteration, the copying left out of the clock.
class RecordingCVT : public GEO::CentroidalVoronoiTesselation {
public:
    RecordingCVT(GEO::Mesh* mesh, std::FILE* out)
        : GEO::CentroidalVoronoiTesselation(mesh, 3), out_(out) {}

    void start() {
        start_ = Clock::now();
        excluded_ = 0.0;
    }

    // Writes the current sites as iterate `iteration_`.
    void record() {
        const auto t0 = Clock::now();
        const double seconds =
            std::chrono::duration<double>(t0 - start_).count() - excluded_;
        const std::uint64_t it = iteration_++;
        std::fwrite(&it, sizeof it, 1, out_);
        std::fwrite(&seconds, sizeof seconds, 1, out_);
        std::fwrite(embedding(0), sizeof(double), 3 * nb_points(), out_);
        excluded_ += std::chrono::duration<double>(Clock::now() - t0).count();
    }

    double elapsed() const {
        return std::chrono::duration<double>(Clock::now() - start_).count() - excluded_;
    }

    std::uint64_t iterates() const { return iteration_; }

    // Energy evaluations of the L-BFGS (its line search may take several an iteration; the
    // Lloyd iterations compute the centroids without this callback).
    std::uint64_t evaluations() const { return evaluations_; }

protected:
    void newiteration() override {
        GEO::CentroidalVoronoiTesselation::newiteration();
        record();
    }

    void funcgrad(GEO::index_t n, double* x, double& f, double* g) override {
        ++evaluations_;
        GEO::CentroidalVoronoiTesselation::funcgrad(n, x, f, g);
    }

private:
    std::FILE* out_;
    Clock::time_point start_;
    double excluded_ = 0.0;
    std::uint64_t iteration_ = 0;
    std::uint64_t evaluations_ = 0;
};

int fail(const std::string& why) {
    std::fprintf(stderr, "geogram_cvt: %s\n", why.c_str());
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 7) {
        return fail("usage: geogram_cvt MESH N SEED LLOYD NEWTON OUT.bin [THREADS]");
    }
    const std::string mesh_path = argv[1];
    const long n = std::atol(argv[2]);
    const int seed = std::atoi(argv[3]);
    const long lloyd = std::atol(argv[4]);
    const long newton = std::atol(argv[5]);
    const std::string out_path = argv[6];
    const long threads = argc > 7 ? std::atol(argv[7]) : 2;
    if (n < 1 || lloyd < 0 || newton < 0 || threads < 1) {
        return fail("N >= 1, LLOYD >= 0, NEWTON >= 0, THREADS >= 1");
    }

    GEO::initialize();
    GEO::CmdLine::import_arg_group("standard");
    GEO::CmdLine::import_arg_group("algo");
    GEO::Process::set_max_threads(GEO::index_t(threads));
    GEO::Logger::instance()->set_quiet(true);

    GEO::Mesh mesh;
    if (!GEO::mesh_load(mesh_path, mesh)) {
        return fail("cannot read " + mesh_path);
    }
    if (!GEO::mesh_tetrahedralize(mesh, false, true)) {
        return fail("mesh_tetrahedralize failed on " + mesh_path);
    }
    std::FILE* out = std::fopen(out_path.c_str(), "wb");
    if (out == nullptr) {
        return fail("cannot write " + out_path);
    }
    const std::uint64_t header = std::uint64_t(n);
    std::fwrite(&header, sizeof header, 1, out);

    // geogram's sampling reseeds its generator from this argument (mesh_sampling.h)
    GEO::CmdLine::set_arg("algo:random_seed", std::to_string(seed));
    GEO::Numeric::random_reset(seed);
    RecordingCVT cvt(&mesh, out);
    cvt.set_volumetric(true);
    cvt.start();
    if (!cvt.compute_initial_sampling(GEO::index_t(n))) {
        std::fclose(out);
        return fail("initial sampling failed");
    }
    cvt.record();
    if (lloyd > 0) {
        cvt.Lloyd_iterations(GEO::index_t(lloyd));
    }
    if (newton > 0) {
        cvt.Newton_iterations(GEO::index_t(newton), 7);
    }
    const double total = cvt.elapsed();
    std::fclose(out);
    std::printf(
        "{\"tets\":%u,\"sites\":%ld,\"iterates\":%llu,\"evaluations\":%llu,\"seconds\":%.6f}\n",
        unsigned(mesh.cells.nb()), n, static_cast<unsigned long long>(cvt.iterates()),
        static_cast<unsigned long long>(cvt.evaluations()), total
    );
    return 0;
}
