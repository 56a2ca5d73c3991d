// Reconstruction at paper scale: 90 views of 6000x4000 of the simulated plant (rendered
// once and cached in build/bench-cache/paper-plant), eq. 1 silhouettes, then on the 1 mm
// paper grid and on 2 mm and 0.5 mm grids: image decode (+ silhouettes) time per
// reduction, dense brute-force SFS (on the whole grid, or timed on slices spread evenly
// over z and extrapolated), hierarchical SFS, SSRM, and peak RSS. Prints one table.
//   build/release/bench/bench_reconstruct [--cache DIR] [--dense-slices auto|all|N] [--voxel-mm LIST] [--decode-sweep
//   0|1]
//                                         [--sfs-runs N]
// --voxel-mm 1 (comma-separated) restricts the rows; --dense-slices N times the dense
// reference on N slices spread evenly over z (0 skips it); the default is the whole grid
// up to 2^30 voxels (1 and 2 mm), 64 slices beyond. A block of slices through the middle
// of the plant is no sample of the grid: its slices cost more than the mean slice.
// --decode-sweep 0 skips the pure-decode timings; --sfs-runs N (default 3) carves N times and
// reports the median.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <CLI/CLI.hpp>

#include "panicle3d/carving/sfs.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/process_memory.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/core/view_source.h"
#include "panicle3d/pipeline/peak_rss.h"
#include "panicle3d/pipeline/reconstruct.h"
#include "panicle3d/simulation/simulator.h"
#include "panicle3d/surface/ssrm.h"

namespace fs = std::filesystem;
using namespace panicle3d;
using Clock = std::chrono::steady_clock;

namespace {

double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// CPU seconds (user + system) of the whole process so far: on a shared machine the wall
// time of a stage depends on the other load, its CPU time much less.
double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

fs::path DefaultCache(const char* argv0) {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) exe = fs::absolute(argv0);
  return exe.parent_path().parent_path().parent_path() / "bench-cache" / "paper-plant";  // build/<dir>/bench/x
}

fs::path EnsurePlant(const fs::path& cache) {
  if (fs::exists(cache / "timestamps.txt")) return cache;
  std::fprintf(stderr, "rendering the paper-scale plant into %s (10-40 min on 2 cores)...\n", cache.c_str());
  simulation::SimulateOptions o;  // 90 views of 6000x4000, seed 1: `panicle3d simulate --views 90`
  o.out_dir = cache;
  fs::create_directories(cache.parent_path());
  simulation::Simulate(o);
  return cache;
}

struct Row {
  double voxel_mm = 0;
  int reduction = 0;
  double decode_s = 0;
  double dense_s = 0;
  int dense_slices = 0;
  bool dense_whole = false;
  bool dense_matches = false;
  double sfs_s = 0;
  double scalar_sfs_s = 0;
  bool scalar_matches = false;
  double avx2_sfs_s = -1;  // < 0: not run (AVX2 is the default, or the CPU lacks it)
  bool avx2_matches = false;
  std::size_t srm = 0;
  double ssrm_s = 0;
  double ssrm_cpu_s = 0;
  std::size_t ssrm_voxels = 0;
  std::uint64_t rss = 0;
};

}  // namespace

int main(int argc, char** argv) {
  panicle3d::KeepFreedMemoryForReuse();
  fs::path cache = DefaultCache(argv[0]);
  std::string dense_slices_arg = "auto";
  bool decode_sweep = true;
  int sfs_runs = 3;
  std::vector<double> voxel_sizes{1.0, 2.0, 0.5};
  CLI::App app{"SFS (dense vs hierarchical), SSRM and image decode on the paper-scale simulated plant"};
  app.add_option("--cache", cache, "the rendered plant (rendered there first if missing: 10-40 min)");
  app.add_option("--voxel-mm", voxel_sizes, "voxel sizes, one row each")->delimiter(',')->check(CLI::PositiveNumber);
  app.add_option("--dense-slices", dense_slices_arg,
                 "dense reference: 'auto' (whole grid up to 2^30 voxels, else 64 slices spread over z), 'all', "
                 "or N slices (0 skips it)")
      ->check(CLI::Validator(
          [](std::string& value) -> std::string {
            const bool count =
                !value.empty() && value.size() < 9 && value.find_first_not_of("0123456789") == std::string::npos;
            return value == "auto" || value == "all" || count ? "" : "'" + value + "' is not auto, all or a count >= 0";
          },
          "auto|all|N"));
  app.add_option("--sfs-runs", sfs_runs, "hierarchical SFS runs per row; the table shows their median")
      ->check(CLI::Range(1, 99));
  app.add_option("--decode-sweep", decode_sweep, "time a decode of all views at 1/1, 1/2, 1/4, 1/8");
  CLI11_PARSE(app, argc, argv);
  // -1: whole grid up to 2^30 voxels, else 64; -2: whole grid; else that many slices.
  const int dense_slices = dense_slices_arg == "auto"  ? -1
                           : dense_slices_arg == "all" ? -2
                                                       : std::stoi(dense_slices_arg);
  try {
    const fs::path root = EnsurePlant(cache);
    pipeline::ReconstructOptions options;
    options.images_dir = root / "images";
    options.rig_path = root / "truth" / "rig.yml";
    options.views.timestamps = root / "timestamps.txt";
    const Rig rig = ReadRigYaml(options.rig_path);
    const std::vector<PosedView> posed = ResolveViews(options.images_dir, options.views, rig);

    // Pure decode at every reduction (all views, parallel).
    std::vector<std::pair<int, double>> decode;
    for (const int r : {1, 2, 4, 8}) {
      if (!decode_sweep) break;
      const auto t = Clock::now();
      tbb::parallel_for(std::size_t(0), posed.size(), [&](std::size_t i) { (void)ReadImage(posed[i].image_path, r); });
      decode.push_back({r, Since(t)});
      std::fprintf(stderr, "decode 1/%d: %.2f s\n", r, decode.back().second);
    }

    std::vector<Row> rows;
    for (const double voxel_mm : voxel_sizes) {
      Row row;
      row.voxel_mm = voxel_mm;
      carving::SfsOptions sfs;
      sfs.grid.voxel_mm = voxel_mm;
      sfs.grid.dims = (Eigen::Vector3d(1024, 1024, 1000) / voxel_mm).cast<int>();
      // The reduction `reconstruct` uses by default (full resolution; 0 would be the
      // footprint rule, which bench_decode_reduction measures).
      row.reduction = options.decode_reduction != 0
                          ? options.decode_reduction
                          : surface::ChooseDecodeReduction(std::max(rig.camera.fx, rig.camera.fy), voxel_mm,
                                                           pipeline::MaxGridDepth(rig, posed, sfs.grid));
      auto t = Clock::now();
      pipeline::LoadedViews loaded = pipeline::LoadViews(options, rig, posed, row.reduction);
      row.decode_s = Since(t);
      std::fprintf(stderr, "%.1f mm: views loaded at 1/%d in %.1f s\n", voxel_mm, row.reduction, row.decode_s);

      // The median of sfs_runs carvings: on a shared VM a single run can be far off.
      std::vector<double> sfs_times;
      carving::Occupancy srm;
      for (int run = 0; run < sfs_runs; ++run) {
        t = Clock::now();
        const double sfs_cpu = CpuSeconds();
        carving::Occupancy carved = carving::CarveHierarchical(loaded.views, sfs);
        sfs_times.push_back(Since(t));
        std::fprintf(stderr, "  hierarchical SFS %.2f s (%.1f CPU s), %zu voxels\n", sfs_times.back(),
                     CpuSeconds() - sfs_cpu, carved.indices.size());
        if (run > 0 && carved.indices != srm.indices) throw std::runtime_error("hierarchical SFS is not deterministic");
        srm = std::move(carved);
      }
      std::sort(sfs_times.begin(), sfs_times.end());
      row.sfs_s = sfs_times[sfs_times.size() / 2];
      row.srm = srm.indices.size();
      // The same carver with the other voxel tests: what the algorithm gains without SIMD,
      // and on CPUs with AVX2 but not AVX-512.
      const auto carve_with = [&](carving::VoxelTestKernel kernel, bool* matches) {
        carving::SfsOptions other = sfs;
        other.voxel_test = kernel;
        t = Clock::now();
        const carving::Occupancy other_srm = carving::CarveHierarchical(loaded.views, other);
        const double seconds = Since(t);
        *matches = other_srm.indices == srm.indices;
        std::fprintf(stderr, "  hierarchical SFS, %s voxel test %.2f s, %s\n", carving::VoxelTestKernelName(kernel),
                     seconds, *matches ? "same voxels" : "DIFFERENT VOXELS");
        return seconds;
      };
      if (sfs.voxel_test != carving::VoxelTestKernel::kAvx2 &&
          carving::VoxelTestKernelAvailable(carving::VoxelTestKernel::kAvx2)) {
        row.avx2_sfs_s = carve_with(carving::VoxelTestKernel::kAvx2, &row.avx2_matches);
      }
      row.scalar_sfs_s = carve_with(carving::VoxelTestKernel::kScalar, &row.scalar_matches);

      // Dense reference: the whole grid, or single slices spread evenly over z (computed in
      // parallel like the whole grid) scaled by nz / slices.
      const int nz = sfs.grid.dims.z();
      const bool whole =
          dense_slices == -2 || (dense_slices == -1 && sfs.grid.VoxelCount() <= (std::uint64_t(1) << 30));
      row.dense_slices = whole ? nz : std::min(dense_slices == -1 ? 64 : dense_slices, nz);
      row.dense_whole = whole;
      if (row.dense_slices > 0) {
        std::vector<int> slices;
        for (int s = 0; s < row.dense_slices && !whole; ++s)
          slices.push_back(int((2 * std::int64_t(s) + 1) * nz / (2 * row.dense_slices)));
        std::vector<std::vector<std::uint64_t>> per_slice(slices.size());
        t = Clock::now();
        std::vector<std::uint64_t> dense;
        if (whole) {
          dense = carving::CarveDense(loaded.views, sfs).indices;
        } else {
          tbb::parallel_for(std::size_t(0), slices.size(), [&](std::size_t s) {
            per_slice[s] = carving::CarveDense(loaded.views, sfs, slices[s], slices[s] + 1).indices;
          });
        }
        row.dense_s = Since(t) * double(nz) / row.dense_slices;
        std::vector<std::uint64_t> expected;
        if (whole) {
          expected = srm.indices;
        } else {
          for (std::size_t s = 0; s < slices.size(); ++s) {
            dense.insert(dense.end(), per_slice[s].begin(), per_slice[s].end());
            const std::uint64_t lo = sfs.grid.Index(0, 0, slices[s]), hi = sfs.grid.Index(0, 0, slices[s] + 1);
            for (const auto i : srm.indices) {
              if (i >= lo && i < hi) expected.push_back(i);
            }
          }
        }
        row.dense_matches = expected == dense;
        std::fprintf(stderr, "  dense SFS%s %.1f s, %s\n", whole ? "" : " (extrapolated)", row.dense_s,
                     row.dense_matches ? "same voxels" : "DIFFERENT VOXELS");
      }

      t = Clock::now();
      const double cpu = CpuSeconds();
      const surface::SurfaceModel ssrm = surface::ColourSurface(loaded.views, loaded.colours, srm);
      row.ssrm_s = Since(t);
      row.ssrm_cpu_s = CpuSeconds() - cpu;
      row.ssrm_voxels = ssrm.indices.size();
      row.rss = pipeline::PeakRssBytes();
      // A digest of the whole model, so that runs of different implementations can be
      // compared for identical output.
      std::uint64_t digest = 1469598103934665603ull;
      const auto mix = [&digest](std::uint64_t x) { digest = (digest ^ x) * 1099511628211ull; };
      for (std::size_t n = 0; n < ssrm.indices.size(); ++n) {
        mix(ssrm.indices[n]);
        mix(ssrm.colours[n][0] | ssrm.colours[n][1] << 8 | ssrm.colours[n][2] << 16);
        mix(ssrm.samples[n]);
        mix(ssrm.views[n]);
      }
      std::fprintf(stderr, "  SSRM %.2f s (%.1f CPU s), %zu voxels, digest %016llx, peak RSS %.2f GB\n", row.ssrm_s,
                   row.ssrm_cpu_s, row.ssrm_voxels, static_cast<unsigned long long>(digest), row.rss / 1e9);
      rows.push_back(row);
    }

    char host[256] = {0};
    gethostname(host, sizeof(host) - 1);
    fmt::print("bench_reconstruct: {} views of {}x{} ({}), {} hardware threads on {}\n", posed.size(), rig.camera.width,
               rig.camera.height, root.string(), std::thread::hardware_concurrency(), host);
    fmt::print("image decode, all views (libjpeg DCT scaling):");
    for (const auto& [r, s] : decode) fmt::print("  1/{}: {:.1f} s", r, s);
    fmt::print("\n\n");
    fmt::print("| voxel | grid | decode R | decode+eq1 s | dense SFS s | hier. SFS s | speed-up | hier. AVX2 s "
               "| hier. scalar s | speed-up | SRM voxels | SSRM s | SSRM voxels | peak RSS GB |\n");
    fmt::print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Row& r : rows) {
      const int n = int(1024 / r.voxel_mm);
      const std::string dense_what =
          r.dense_whole ? "whole grid" : fmt::format("{} of {} slices", r.dense_slices, int(1000 / r.voxel_mm));
      const std::string avx2 =
          r.avx2_sfs_s < 0 ? "-" : fmt::format("{:.2f}{}", r.avx2_sfs_s, r.avx2_matches ? "" : " (DIFFERENT)");
      fmt::print(
          "| {} mm | {}x{}x{} | 1/{} | {:.1f} | {:.1f} ({}{}) | {:.2f} | {:.1f}x | {} | {:.2f}{} | {:.1f}x | {} | "
          "{:.2f} | {} | {:.2f} |\n",
          r.voxel_mm, n, n, int(1000 / r.voxel_mm), r.reduction, r.decode_s, r.dense_s, dense_what,
          r.dense_matches ? ", equal" : ", DIFFERENT", r.sfs_s, r.dense_s / r.sfs_s, avx2, r.scalar_sfs_s,
          r.scalar_matches ? "" : " (DIFFERENT)", r.dense_s / r.scalar_sfs_s, r.srm, r.ssrm_s, r.ssrm_voxels,
          r.rss / 1e9);
    }
    fmt::print("\npeak RSS is cumulative over the rows (VmHWM); hier. SFS is the median of {} runs with the default "
               "voxel test ({}), 'hier. AVX2' and 'hier. scalar' one run each with those; dense SFS on the whole "
               "grid, or on single slices spread evenly over z and scaled by nz / slices, with the scalar test.\n",
               sfs_runs, carving::VoxelTestKernelName(carving::FastestVoxelTestKernel()));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_reconstruct: %s\n", e.what());
    return 1;
  }
  return 0;
}
