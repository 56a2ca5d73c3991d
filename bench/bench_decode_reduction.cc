// How far carving at a reduced decode drifts from carving at full resolution: for each
// voxel size, the plant's views decoded at 1/1, 1/2, 1/4 and 1/8 (eq. 1 silhouettes on
// the reduced images, as `reconstruct --decode-reduction R` computes them), carved, and
// the SRM's Jaccard index against the full-resolution SRM, with the decode, SFS and SSRM
// seconds. Marks the reduction that the footprint rule (surface::ChooseDecodeReduction)
// would pick. Prints one table.
//   build/release/bench/bench_decode_reduction [--plant DIR] [--voxel-mm 1,2,4,5] [--reductions 1,2,4,8]
// --plant defaults to bench_reconstruct's cached paper-scale plant.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "panicle3d/carving/sfs.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/core/view_source.h"
#include "panicle3d/pipeline/reconstruct.h"
#include "panicle3d/surface/ssrm.h"

namespace fs = std::filesystem;
using namespace panicle3d;
using Clock = std::chrono::steady_clock;

namespace {

double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

fs::path DefaultPlant() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return exe.parent_path().parent_path().parent_path() / "bench-cache" / "paper-plant";  // build/<dir>/bench/x
}

struct Row {
  double voxel_mm = 0;
  int reduction = 1;
  bool automatic = false;
  std::size_t srm = 0;
  double jaccard = 1;
  double decode_s = 0, sfs_s = 0, ssrm_s = 0;
};

double Jaccard(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b) {
  std::vector<std::uint64_t> common;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common));
  const double joined = double(a.size() + b.size() - common.size());
  return joined > 0 ? double(common.size()) / joined : 1.0;
}

// The voxel size's rows, one per reduction; the first reduction must be 1.
std::vector<Row> MeasureVoxelSize(const pipeline::ReconstructOptions& base, const Rig& rig,
                                  const std::vector<PosedView>& posed, double voxel_mm,
                                  const std::vector<int>& reductions) {
  pipeline::ReconstructOptions options = base;
  options.sfs.grid.voxel_mm = voxel_mm;
  options.sfs.grid.dims = (Eigen::Vector3d(1024, 1024, 1000) / voxel_mm).cast<int>();
  const double max_depth = pipeline::MaxGridDepth(rig, posed, options.sfs.grid);
  const int automatic = surface::ChooseDecodeReduction(std::max(rig.camera.fx, rig.camera.fy), voxel_mm, max_depth);
  std::vector<Row> rows;
  std::vector<std::uint64_t> full;
  for (const int r : reductions) {
    Row row;
    row.voxel_mm = voxel_mm;
    row.reduction = r;
    row.automatic = r == automatic;
    auto t = Clock::now();
    const pipeline::LoadedViews loaded = pipeline::LoadViews(options, rig, posed, r);
    row.decode_s = Since(t);
    t = Clock::now();
    const carving::Occupancy srm = carving::CarveHierarchical(loaded.views, options.sfs);
    row.sfs_s = Since(t);
    t = Clock::now();
    (void)surface::ColourSurface(loaded.views, loaded.colours, srm);
    row.ssrm_s = Since(t);
    row.srm = srm.indices.size();
    if (r == 1) full = srm.indices;
    row.jaccard = Jaccard(srm.indices, full);
    std::fprintf(stderr, "%.1f mm, 1/%d: %zu voxels, Jaccard %.4f\n", voxel_mm, r, row.srm, row.jaccard);
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path plant = DefaultPlant();
  std::vector<double> voxel_sizes = {1, 2, 4, 5};
  std::vector<int> reductions = {1, 2, 4, 8};
  CLI::App app{"SRM at reduced decode scales against full resolution"};
  app.add_option("--plant", plant, "a simulated plant folder (images/, truth/rig.yml, timestamps.txt)");
  app.add_option("--voxel-mm", voxel_sizes, "voxel sizes, one block of rows each")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  app.add_option("--reductions", reductions, "decode reductions, starting with 1")->delimiter(',');
  CLI11_PARSE(app, argc, argv);
  if (reductions.empty() || reductions.front() != 1) {
    std::fprintf(stderr, "bench_decode_reduction: --reductions must start with 1 (the reference)\n");
    return 1;
  }
  try {
    pipeline::ReconstructOptions options;
    options.images_dir = plant / "images";
    options.rig_path = plant / "truth" / "rig.yml";
    options.views.timestamps = plant / "timestamps.txt";
    const Rig rig = ReadRigYaml(options.rig_path);
    const std::vector<PosedView> posed = ResolveViews(options.images_dir, options.views, rig);
    fmt::print("bench_decode_reduction: {} views of {}x{} ({})\n\n", posed.size(), rig.camera.width, rig.camera.height,
               plant.string());
    fmt::print("| voxel | decode R | footprint rule | SRM voxels | Jaccard vs 1/1 | decode+eq1 s | SFS s | SSRM s |\n");
    fmt::print("|---|---|---|---|---|---|---|---|\n");
    for (const double voxel_mm : voxel_sizes) {
      for (const Row& r : MeasureVoxelSize(options, rig, posed, voxel_mm, reductions)) {
        fmt::print("| {} mm | 1/{} | {} | {} | {:.4f} | {:.1f} | {:.2f} | {:.2f} |\n", r.voxel_mm, r.reduction,
                   r.automatic ? "picks it" : "", r.srm, r.jaccard, r.decode_s, r.sfs_s, r.ssrm_s);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_decode_reduction: %s\n", e.what());
    return 1;
  }
  return 0;
}
