#include "panicle3d/simulation/simulator.h"

#include <atomic>
#include <chrono>
#include <cmath>

#include <tbb/parallel_for.h>
#include <nlohmann/json.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/core/persistence.hpp>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/exif.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/core/staging_directory.h"
#include "panicle3d/core/timestamps.h"
#include "panicle3d/simulation/bvh.h"
#include "panicle3d/simulation/random.h"
#include "panicle3d/simulation/truth_voxels.h"

namespace panicle3d::simulation {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

void WriteMatrix(cv::FileStorage& storage, const std::string& key, const Eigen::MatrixXd& m) {
  cv::Mat mat;
  cv::eigen2cv(m, mat);
  storage << key << mat;
}

std::vector<TimedImage> MakeTimestamps(const SimulateOptions& o, const std::string& extension, Random& random) {
  std::vector<TimedImage> times;
  for (int i = 0; i < o.views; ++i) {
    const double jitter = i == 0 ? 0.0 : std::round(random.Uniform(-o.timestamp_jitter_ms, o.timestamp_jitter_ms));
    times.push_back(
        {ViewStem(i, o.views) + extension, std::round(o.first_time_ms + i * o.capture_interval_ms) + jitter});
  }
  return times;
}

PointCloud TruthCloud(const TruthVoxels& truth, const VoxelGrid& grid) {
  PointCloud cloud = VoxelCentresCloud(grid, truth.indices);
  cloud.scalars.push_back(
      {"label", PlyScalarType::kUChar, std::vector<double>(truth.is_panicle.begin(), truth.is_panicle.end())});
  cloud.scalars.push_back(
      {"panicle", PlyScalarType::kInt, std::vector<double>(truth.panicle.begin(), truth.panicle.end())});
  return cloud;
}

// Warns when part of the plant leaves the image in some view: SFS would carve it.
void CheckFraming(const PlantModel& plant, const Rig& rig, const std::vector<TimedImage>& times,
                  std::vector<std::string>* warnings) {
  Bounds bounds;
  for (const auto& p : plant.primitives) {
    if (p.label != SurfaceLabel::kBackground) bounds.Extend(PrimitiveBounds(p));
  }
  for (const auto& view : times) {
    const double theta = TurnAngleDeg(rig.angular_speed_deg_per_s, view.time_ms, times.front().time_ms);
    const Eigen::Isometry3d pose = rig.CameraFromPlant(theta);
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d x(corner & 1 ? bounds.max.x() : bounds.min.x(),
                              corner & 2 ? bounds.max.y() : bounds.min.y(),
                              corner & 4 ? bounds.max.z() : bounds.min.z());
      const Eigen::Vector3d c = pose * x;
      if (c.z() <= 0 || !rig.camera.InImage(rig.camera.Project(c))) {
        warnings->push_back(fmt::format("the plant's bounding box leaves the image in view {}; parts of the plant may "
                                        "be cut off (move the camera back or use a wider lens)",
                                        view.file_name));
        return;
      }
    }
  }
}

void RenderCalibration(const SimulateOptions& o, const Rig& rig, const fs::path& root, const std::string& extension,
                       const ProgressCallback& progress) {
  const fs::path intrinsics_dir = root / "calib" / "intrinsics";
  const fs::path turntable_dir = root / "calib" / "turntable";
  fs::create_directories(intrinsics_dir);
  fs::create_directories(turntable_dir);
  cv::FileStorage truth((root / "truth" / "calibration.yml").string(), cv::FileStorage::WRITE);
  truth << "pattern_inner_corners_x" << o.board.InnerCornersX() << "pattern_inner_corners_y" << o.board.InnerCornersY()
        << "square_mm" << o.board.square_mm;

  RenderOptions render = o.render;
  const std::vector<BoardPose> poses =
      SampleIntrinsicBoardPoses(rig.camera, o.board, o.calibration_intrinsic_views, o.seed);
  const std::size_t total = poses.size() + std::size_t(o.views);
  std::atomic<std::size_t> done{0};
  truth << "intrinsics"
        << "[";
  for (std::size_t i = 0; i < poses.size(); ++i) {
    truth << "{"
          << "image" << fmt::format("board_{:02d}{}", i, extension);
    WriteMatrix(truth, "R_camera_from_board", poses[i].R);
    WriteMatrix(truth, "t_camera_from_board_mm", poses[i].t);
    truth << "}";
  }
  truth << "]";
  // Held in front of the camera: the board is placed in the plant frame of view 0.
  const Eigen::Isometry3d plant_from_camera = rig.CameraFromPlant(0.0).inverse();
  tbb::parallel_for(std::size_t(0), poses.size(), [&](std::size_t i) {
    BoardPose in_plant;
    in_plant.R = plant_from_camera.linear() * poses[i].R;
    in_plant.t = plant_from_camera * poses[i].t;
    const std::vector<Primitive> scene{MakeBoardPrimitive(o.board, in_plant)};
    const Bvh bvh(scene);
    render.noise_seed = o.seed + 1000;
    const RenderedView view = RenderView(scene, bvh, rig, 0.0, render, 100000 + i);
    WriteImage(intrinsics_dir / fmt::format("board_{:02d}{}", i, extension), view.image_bgr, o.jpeg_quality);
    ReportProgress(progress, "calibration", ++done, total);
  });

  // On the turntable, with the turntable itself, over a full turn.
  const BoardPose board_on_table = TurntableBoardPose(o.board);
  std::vector<Primitive> scene{MakeBoardPrimitive(o.board, board_on_table)};
  Primitive table = MakeCylinder(o.plant.turntable_radius_mm, -30.0, 0.0);
  table.object_id = 2;
  table.rgb = table.top_rgb = {0.11f, 0.12f, 0.16f};
  scene.push_back(table);
  const Bvh bvh(scene);
  Random random(o.seed ^ 0x7AB1Eull);
  std::vector<TimedImage> times;
  const double step_ms = 360.0 / std::abs(rig.angular_speed_deg_per_s) * 1000.0 / o.views;
  for (int i = 0; i < o.views; ++i) {
    const double jitter = i == 0 ? 0.0 : std::round(random.Uniform(-o.timestamp_jitter_ms, o.timestamp_jitter_ms));
    times.push_back({fmt::format("board_{:03d}{}", i, extension), std::round(o.first_time_ms + i * step_ms) + jitter});
  }
  tbb::parallel_for(0, o.views, [&](int i) {
    const double theta = TurnAngleDeg(rig.angular_speed_deg_per_s, times[i].time_ms, times.front().time_ms);
    RenderOptions r = render;
    r.noise_seed = o.seed + 2000;
    const RenderedView view = RenderView(scene, bvh, rig, theta, r, 200000 + i);
    WriteImage(turntable_dir / times[i].file_name, view.image_bgr, o.jpeg_quality);
    ReportProgress(progress, "calibration", ++done, total);
  });
  WriteTimestamps(turntable_dir / "timestamps.txt", times);
  WriteMatrix(truth, "R_plant_from_board", board_on_table.R);
  WriteMatrix(truth, "t_plant_from_board_mm", board_on_table.t);
  truth.release();
}

PlantModel GeneratePlantFor(const SimulateOptions& options) {
  PlantOptions plant_options = options.plant;
  plant_options.seed = options.seed;
  plant_options.stage = options.stage;
  return GeneratePlant(plant_options);
}

void CountPlantParts(const PlantModel& plant, SimulateResult* result) {
  result->tillers = plant.tillers;
  result->leaves = plant.leaves;
  result->panicles = plant.panicles;
  result->grains = plant.grains;
  result->primitives = plant.primitives.size();
}

// The simulated capture day: the times of timestamps.txt are ms after its midnight.
constexpr double kCaptureDayMs = 1780272000000.0;  // 2026-06-01 00:00 UTC, since the epoch

// A view as a camera writes it: a JPEG also carries its capture time in its EXIF, so
// `--timestamps exif` reads the times timestamps.txt lists.
void WriteView(const fs::path& path, const cv::Mat& bgr, int jpeg_quality, double time_ms) {
  std::vector<unsigned char> bytes = EncodeImage(path, bgr, jpeg_quality);
  if (path.extension() == ".jpg") bytes = WithExifCaptureTime(bytes, kCaptureDayMs + time_ms);
  WriteBytesAtomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// Every view's image and its silhouette and panicle masks.
void RenderViews(const SimulateOptions& options, const PlantModel& plant, const Bvh& bvh, const Rig& rig,
                 const std::vector<TimedImage>& times, const fs::path& root, const ProgressCallback& progress) {
  RenderOptions render = options.render;
  render.noise_seed = options.seed;
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(0, options.views, [&](int i) {
    const double theta = TurnAngleDeg(rig.angular_speed_deg_per_s, times[i].time_ms, times.front().time_ms);
    const RenderedView view = RenderView(plant.primitives, bvh, rig, theta, render, std::uint64_t(i));
    const std::string stem = ViewStem(i, options.views);
    WriteView(root / "images" / times[i].file_name, view.image_bgr, options.jpeg_quality, times[i].time_ms);
    WriteMask(root / "masks" / "silhouette" / (stem + ".png"), view.silhouette);
    WriteMask(root / "masks" / "panicle" / (stem + ".png"), view.panicle);
    ReportProgress(progress, "render", ++done, std::size_t(options.views));
  });
}

// truth/voxels.ply, with its counts (and a warning for plant outside the grid) in
// `result`; returns the voxels of each panicle (TruthVoxels::VoxelsPerPanicle).
std::vector<std::size_t> WriteTruthVoxels(const SimulateOptions& options, const PlantModel& plant, const fs::path& root,
                                          SimulateResult* result, const ProgressCallback& progress) {
  ReportProgress(progress, "truth voxels", 0, 1);
  const TruthVoxels truth = VoxelizePlant(plant.primitives, options.grid);
  result->truth_voxels = truth.indices.size();
  result->truth_panicle_voxels = truth.PanicleCount();
  result->truth_outside_grid = truth.outside_grid;
  if (truth.outside_grid > 0) {
    result->warnings.push_back(fmt::format("{} plant voxel samples fall outside the voxel grid and are not in "
                                           "truth/voxels.ply; enlarge `grid_dims`",
                                           truth.outside_grid));
  }
  WritePly(root / "truth" / "voxels.ply", TruthCloud(truth, options.grid));
  ReportProgress(progress, "truth voxels", 1, 1);
  return truth.VoxelsPerPanicle(plant.panicles);
}

nlohmann::json Point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

// truth/panicles.json: the generator's record of each panicle, and its truth voxels when
// they were computed (`voxels_per_panicle` empty otherwise).
nlohmann::json PanicleTruth(const PlantModel& plant, const std::vector<std::size_t>& voxels_per_panicle,
                            double voxel_mm) {
  nlohmann::json panicles = nlohmann::json::array();
  for (const PanicleRecord& r : plant.panicle_records) {
    nlohmann::json rachis = nlohmann::json::array();
    for (const Eigen::Vector3d& p : r.rachis) rachis.push_back(Point(p));
    nlohmann::json record = {{"panicle", r.id},
                             {"base_mm", Point(r.Neck())},
                             {"tip_mm", Point(r.Tip())},
                             {"length_mm", r.LengthMm()},
                             {"primary_branches", r.primary_branches},
                             {"grains", r.grains},
                             {"rachis_mm", rachis}};
    if (!voxels_per_panicle.empty()) {
      record["voxels"] = voxels_per_panicle.at(std::size_t(r.id));
      record["volume_mm3"] = double(voxels_per_panicle.at(std::size_t(r.id))) * voxel_mm * voxel_mm * voxel_mm;
    }
    panicles.push_back(record);
  }
  return {{"version", PANICLE3D_VERSION}, {"frame", "plant"}, {"units", "mm"}, {"panicles", panicles}};
}

// simulation.json.
nlohmann::json SimulationSummary(const SimulateOptions& options, const PlantModel& plant,
                                 const SimulateResult& result) {
  const Rig& rig = result.rig;
  return {{"version", PANICLE3D_VERSION},
          {"seed", options.seed},
          {"stage", ToString(options.stage)},
          {"views", options.views},
          {"image_size", {rig.camera.width, rig.camera.height}},
          {"plant",
           {{"tillers", plant.tillers},
            {"leaves", plant.leaves},
            {"panicles", plant.panicles},
            {"grains", plant.grains},
            {"primitives", plant.primitives.size()},
            {"height_mm", plant.top_z_mm},
            {"max_radius_mm", plant.max_radius_mm}}},
          {"grid",
           {{"origin_mm", {options.grid.origin_mm.x(), options.grid.origin_mm.y(), options.grid.origin_mm.z()}},
            {"dims", {options.grid.dims.x(), options.grid.dims.y(), options.grid.dims.z()}},
            {"voxel_mm", options.grid.voxel_mm}}},
          {"truth_voxels",
           {{"total", result.truth_voxels},
            {"panicle", result.truth_panicle_voxels},
            {"outside_grid", result.truth_outside_grid}}},
          {"seconds",
           {{"generate", result.seconds_generate},
            {"render", result.seconds_render},
            {"voxelize", result.seconds_voxelize},
            {"calibration", result.seconds_calibration}}},
          {"warnings", result.warnings}};
}

}  // namespace

std::string ViewStem(int index, int views) {
  const int digits = std::max(3, int(std::to_string(std::max(1, views - 1)).size()));
  return fmt::format("view_{:0{}d}", index, digits);
}

SimulateResult Simulate(const SimulateOptions& options, const ProgressCallback& progress) {
  options.Check();
  const auto start = Clock::now();
  SimulateResult result;
  result.rig = MakeSimulatedRig(options.rig);
  const Rig& rig = result.rig;

  StagingDirectory staging(options.out_dir, options.overwrite);
  const fs::path& root = staging.path();
  for (const char* sub : {"images", "masks/silhouette", "masks/panicle", "truth"}) fs::create_directories(root / sub);

  auto t0 = Clock::now();
  const PlantModel plant = GeneratePlantFor(options);
  const Bvh bvh(plant.primitives);
  result.seconds_generate = SecondsSince(t0);
  CountPlantParts(plant, &result);

  const std::string extension = "." + options.image_format;
  Random random(options.seed ^ 0x71BE5ull);
  const std::vector<TimedImage> times = MakeTimestamps(options, extension, random);
  result.views = options.views;
  CheckFraming(plant, rig, times, &result.warnings);

  t0 = Clock::now();
  RenderViews(options, plant, bvh, rig, times, root, progress);
  result.seconds_render = SecondsSince(t0);
  WriteTimestamps(root / "timestamps.txt", times);

  t0 = Clock::now();
  std::vector<std::size_t> voxels_per_panicle;
  if (options.write_truth_voxels) voxels_per_panicle = WriteTruthVoxels(options, plant, root, &result, progress);
  WriteBytesAtomically(root / "truth" / "panicles.json",
                       JsonText(PanicleTruth(plant, voxels_per_panicle, options.grid.voxel_mm)));
  result.seconds_voxelize = SecondsSince(t0);

  t0 = Clock::now();
  if (options.calibration) RenderCalibration(options, rig, root, extension, progress);
  result.seconds_calibration = SecondsSince(t0);

  WriteRigYaml(root / "truth" / "rig.yml", rig);
  WriteCameraYaml(root / "truth" / "camera.yml", rig.camera);
  result.seconds_total = SecondsSince(start);
  WriteBytesAtomically(root / "simulation.json", JsonText(SimulationSummary(options, plant, result)));
  staging.Commit();
  result.seconds_total = SecondsSince(start);
  return result;
}

}  // namespace panicle3d::simulation
