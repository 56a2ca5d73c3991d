#pragma once
// `panicle3d simulate`: a potted rice plant on the paper's turntable rig, rendered from
// every view with exact ground truth (silhouette and panicle masks, occupied voxels),
// optionally with chessboard sequences for calibration. The embedded default data set
// of the demo, the tests, the training and the benchmarks.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "panicle3d/core/progress.h"
#include "panicle3d/core/rig.h"
#include "panicle3d/core/voxel_grid.h"
#include "panicle3d/simulation/calibration_targets.h"
#include "panicle3d/simulation/plant_generator.h"
#include "panicle3d/simulation/renderer.h"
#include "panicle3d/simulation/simulated_rig.h"

namespace panicle3d::simulation {

struct SimulateOptions {
  std::filesystem::path out_dir;      // created; must not exist unless overwrite
  bool overwrite = false;             // replace an existing out_dir once the new one is complete
  std::uint64_t seed = 1;             // plant shape, timestamps jitter, noise, board poses
  int views = 90;                     // paper: 90 views, one every 2 s at 2 deg/s
  double capture_interval_ms = 2000;  // paper: the camera shoots every 2 s
  double timestamp_jitter_ms = 15;    // +- uniform jitter of the recorded capture times
  double first_time_ms = 36000000;    // capture time of the first view (10:00:00.000)
  std::string image_format = "jpg";   // jpg or png
  int jpeg_quality = 95;
  bool write_truth_voxels = true;  // truth/voxels.ply on `grid`
  VoxelGrid grid;                  // default grid (docs/formats.md#voxel-grid)
  bool calibration = false;        // also write calib/intrinsics and calib/turntable
  int calibration_intrinsic_views = 20;
  ChessboardSpec board;     // 15x10 squares (14x9 inner corners) of 30 mm
  SimulatedRigOptions rig;  // paper rig at 6000x4000
  PlantOptions plant;       // seed and stage are taken from this struct's seed/stage
  GrowthStage stage = GrowthStage::kFlowering;
  RenderOptions render;

  // Every option of the data set, with those of the grid, board, rig, plant and renderer
  // (see their Declare for the fields that are not options).
  void Declare(OptionSet& set);
  void Check() const;
};

struct SimulateResult {
  Rig rig;
  int views = 0;
  int tillers = 0, leaves = 0, panicles = 0, grains = 0;
  std::size_t primitives = 0;
  std::uint64_t truth_voxels = 0, truth_panicle_voxels = 0, truth_outside_grid = 0;
  double seconds_generate = 0, seconds_render = 0, seconds_voxelize = 0, seconds_calibration = 0, seconds_total = 0;
  std::vector<std::string> warnings;
};

// Writes everything into a temporary sibling of out_dir and renames it into place when
// complete, so an interrupted run leaves no half-written data set.
SimulateResult Simulate(const SimulateOptions& options, const ProgressCallback& progress = {});

// File name stem of view i ("view_000"), shared with the tests and benchmarks.
std::string ViewStem(int index, int views);

}  // namespace panicle3d::simulation
