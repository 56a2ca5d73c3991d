// The declared options of `simulate` (core/options.h) and their checks: the data set, the
// plant, the rig, the renderer and the calibration board.
#include <cmath>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"
#include "panicle3d/simulation/simulator.h"

namespace panicle3d::simulation {
namespace {

const EnumNames<GrowthStage>& GrowthStageNames() {
  static const EnumNames<GrowthStage> names{{GrowthStage::kFlowering, "flowering"}, {GrowthStage::kMature, "mature"}};
  return names;
}

}  // namespace

std::string ToString(GrowthStage stage) { return NameOf(GrowthStageNames(), stage); }

void PlantOptions::Declare(OptionSet& set) {
  set.Int("min_tillers", &min_tillers, "fewest tillers").Range(1, 200);
  set.Int("max_tillers", &max_tillers, "most tillers (the count is drawn uniformly from min to max)").Range(1, 200);
  set.Number("pot_radius_mm", &pot_radius_mm, "pot radius, mm").Positive();
  set.Number("pot_height_mm", &pot_height_mm, "soil surface height above the table, mm").Positive();
  set.Number("turntable_radius_mm", &turntable_radius_mm, "turntable radius, mm (wider than the pot)").Positive();
  set.Number("leaf_thickness_mm", &leaf_thickness_mm, "leaf blade thickness, mm").Positive();
  set.Number("branch_radius_mm", &branch_radius_mm, "radius of the finest panicle branches, mm").Positive();
  set.Number("plant_scale", &scale, "whole plant scale (1: a plant 0.7-0.8 m tall)").Min(0.1, true).Max(5, true);
}

void PlantOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (max_tillers < min_tillers) {
    ThrowOptionError("max_tillers", "{} is below `min_tillers` {}; give at least as many", max_tillers, min_tillers);
  }
  if (!(turntable_radius_mm > pot_radius_mm)) {
    ThrowOptionError("turntable_radius_mm", "{} mm is not wider than `pot_radius_mm` {} mm; the pot stands on it",
                     turntable_radius_mm, pot_radius_mm);
  }
}

void SimulatedRigOptions::Declare(OptionSet& set) {
  set.Int("width", &width, "image width in pixels (paper: 6000)").Range(16, 20000);
  set.Int("height", &height, "image height in pixels (paper: 4000)").Range(16, 20000);
  set.Number("focal_mm", &focal_mm, "lens focal length, mm (paper: 18)").Positive();
  set.Number("sensor_width_mm", &sensor_width_mm, "sensor width, mm (APS-C: 22.3)").Positive();
  set.Number("principal_offset_x", &principal_offset_x, "principal point offset from the centre, share of the width");
  set.Number("principal_offset_y", &principal_offset_y, "principal point offset from the centre, share of the height");
  set.Number("k1", &k1, "radial distortion k1");
  set.Number("k2", &k2, "radial distortion k2");
  set.Number("p1", &p1, "tangential distortion p1");
  set.Number("p2", &p2, "tangential distortion p2");
  set.Number("k3", &k3, "radial distortion k3");
  set.Number("camera_distance_mm", &camera_distance_mm, "horizontal distance of the camera from the turntable axis, mm")
      .Min(100, true);
  set.Number("camera_height_mm", &camera_height_mm, "camera height above the table top, mm");
  set.Number("target_height_mm", &target_height_mm, "height on the axis the camera aims at, mm");
  set.Number("axis_tilt_deg", &axis_tilt_deg, "tilt of the turntable axis from the vertical, deg")
      .Min(-30, true)
      .Max(30, true);
  set.Number("axis_tilt_azimuth_deg", &axis_tilt_azimuth_deg, "direction of that tilt, deg");
  set.Number("speed_deg_s", &angular_speed_deg_per_s, "signed turntable speed, deg/s (paper: 2)");
}

void SimulatedRigOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (angular_speed_deg_per_s == 0) ThrowOptionError("speed_deg_s", "the turntable must turn; give a non-zero speed");
}

void RenderOptions::Declare(OptionSet& set) {
  set.Int("supersampling", &supersampling, "samples per pixel side at edges").Range(1, 16);
  set.Number("noise_sigma", &noise_sigma, "sensor noise, 8-bit units").Min(0).Max(100, true);
  set.Number("ambient", &ambient, "ambient share of the lighting").Min(0);
  set.Number("diffuse", &diffuse, "diffuse (Lambert) share of the lighting").Min(0);
  set.Vector("light_direction", &light_direction_camera,
             "direction toward the lamp in camera axes x,y,z (x right, y down, z forward)");
}

void RenderOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (light_direction_camera.norm() < 1e-9) ThrowOptionError("light_direction", "give a non-zero direction");
}

void ChessboardSpec::Declare(OptionSet& set) {
  set.Int("board_squares_x", &squares_x, "calibration board: squares along its x axis").Range(3, 100);
  set.Int("board_squares_y", &squares_y, "calibration board: squares along its y axis").Range(3, 100);
  set.Number("board_square_mm", &square_mm, "calibration board: square edge, mm").Positive();
}

void ChessboardSpec::Check() const { CheckDeclaredRanges(*this); }

void SimulateOptions::Declare(OptionSet& set) {
  set.Path("out", &out_dir, PathRole::kOutput, "output folder (created)").NoEffectOnOutput();
  set.Flag("overwrite", &overwrite, "replace an existing output folder").NoEffectOnOutput();
  set.Int("seed", &seed, "random seed: same seed, same bytes");
  set.Enum("stage", &stage, GrowthStageNames(), "growth stage: flowering or mature");
  set.Int("views", &views, "number of turntable views (paper: 90)").Range(1, 3600);
  set.Number("capture_interval_ms", &capture_interval_ms, "time between two views, ms (paper: 2000)").Positive();
  set.Number("timestamp_jitter_ms", &timestamp_jitter_ms, "+- uniform jitter of the recorded capture times, ms").Min(0);
  set.Number("first_time_ms", &first_time_ms, "capture time of the first view, ms since midnight");
  set.Text("format", &image_format, "image format: jpg or png");
  set.Int("jpeg_quality", &jpeg_quality, "JPEG quality").Range(1, 100);
  set.NegatedFlag("no_truth_voxels", &write_truth_voxels, "skip truth/voxels.ply");
  grid.Declare(set);
  set.Flag("calibration", &calibration, "also render chessboard sequences into calib/");
  set.Int("calibration_views", &calibration_intrinsic_views, "chessboard views for intrinsics").Range(5, 200);
  board.Declare(set);
  rig.Declare(set);
  plant.Declare(set);
  render.Declare(set);
}

void SimulateOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (out_dir.empty()) ThrowOptionError("out", "give an output folder");
  if (!(timestamp_jitter_ms < 0.5 * capture_interval_ms)) {
    ThrowOptionError("timestamp_jitter_ms", "{} ms is not below half of `capture_interval_ms` {} ms",
                     timestamp_jitter_ms, capture_interval_ms);
  }
  if (image_format != "jpg" && image_format != "png") ThrowOptionError("format", "{}: use jpg or png", image_format);
  grid.CheckDeclared();
  board.Check();
  rig.Check();
  plant.Check();
  render.Check();
  // Truth voxels are sparse, but each one costs ~16 bytes while being collected.
  if (write_truth_voxels && grid.voxel_mm < 0.2) {
    ThrowOptionError("voxel_mm",
                     "{}: truth voxels below 0.2 mm would need tens of GB; use 0.2 mm or more, or "
                     "`no_truth_voxels`",
                     grid.voxel_mm);
  }
}

}  // namespace panicle3d::simulation
