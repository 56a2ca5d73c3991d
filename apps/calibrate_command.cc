// panicle3d calibrate intrinsics|turntable|check: parses options into the calibration
// library's Options structs and prints the result tables.
#include <memory>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "panicle3d/calibration/intrinsics.h"
#include "panicle3d/calibration/overlay.h"
#include "panicle3d/calibration/turntable.h"

namespace panicle3d::cli {
namespace {

struct PatternArguments {
  std::string pattern = "14x9";
  double square_mm = 30.0;
};

void AddPatternOptions(CLI::App* cmd, PatternArguments* p) {
  cmd->add_option("--pattern", p->pattern, "inner corners COLSxROWS (paper's 15x10-square board: 14x9)");
  cmd->add_option("--square-mm", p->square_mm, "printed square size in mm")->required();
}

void PrintViews(const std::vector<calibration::CalibrationView>& views) {
  fmt::print("  {:<32} {:<8} {:>9}  {}\n", "view", "status", "rms px", "reason");
  for (const auto& v : views) {
    fmt::print("  {:<32} {:<8} {:>9}  {}\n", v.file_name, v.used ? "used" : "skipped",
               v.rms_px >= 0 ? fmt::format("{:.3f}", v.rms_px) : "-", v.reason);
  }
}

void RegisterIntrinsics(CLI::App* parent, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<calibration::IntrinsicsOptions>();
  auto pattern = std::make_shared<PatternArguments>();
  options->out = "camera.yml";
  CLI::App* cmd = parent->add_subcommand("intrinsics", "camera intrinsics from close-up chessboard photos (Zhang)");
  cmd->add_option("--images", options->images_dir, "folder of chessboard photos")->required();
  AddPatternOptions(cmd, pattern.get());
  cmd->add_option("--out", options->out, "camera.yml to write (default camera.yml)");
  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      options->pattern = calibration::ParsePattern(pattern->pattern, pattern->square_mm);
      StderrProgress progress(flags.quiet);
      const calibration::IntrinsicsResult r = calibration::CalibrateIntrinsics(*options, progress.AsCallback());
      const Camera& c = r.camera;
      fmt::print("calibrated {} from {} of {} views ({} solve(s)): RMS {:.3f} px\n", options->out.string(),
                 r.used_views, r.views.size(), r.rounds, r.rms_px);
      fmt::print("  fx {:.3f}  fy {:.3f}  cx {:.3f}  cy {:.3f}  ({}x{})\n", c.fx, c.fy, c.cx, c.cy, c.width, c.height);
      fmt::print("  k1 {:.6f}  k2 {:.6f}  p1 {:.6f}  p2 {:.6f}  k3 {:.6f}\n", c.k1, c.k2, c.p1, c.p2, c.k3);
      PrintViews(r.views);
      fmt::print("  seconds    detect {:.2f}, solve {:.2f}\n", r.seconds_detect, r.seconds_solve);
    };
  });
}

void RegisterTurntable(CLI::App* parent, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<calibration::TurntableOptions>();
  auto pattern = std::make_shared<PatternArguments>();
  options->out = "rig.yml";
  CLI::App* cmd = parent->add_subcommand("turntable", "rotation axis and camera-from-world pose from a board on the "
                                                      "turntable");
  cmd->add_option("--images", options->images_dir, "folder of turntable chessboard images")->required();
  cmd->add_option("--timestamps", options->timestamps, "timestamps.txt of those images")->required();
  cmd->add_option("--camera", options->camera_yml, "camera.yml from calibrate intrinsics")->required();
  AddPatternOptions(cmd, pattern.get());
  cmd->add_option("--speed-deg-s", options->nominal_speed_deg_per_s,
                  "nominal signed turntable speed, deg/s (paper: 2); warns if the estimate differs by > 1 %");
  cmd->add_option("--table-offset-mm", options->table_offset_mm,
                  "height of the board's lowest inner corner row above the turntable top (default 0)");
  cmd->add_option("--out", options->out, "rig.yml to write (default rig.yml)");
  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      options->pattern = calibration::ParsePattern(pattern->pattern, pattern->square_mm);
      StderrProgress progress(flags.quiet);
      const calibration::TurntableResult r = calibration::CalibrateTurntable(*options, progress.AsCallback());
      for (const auto& w : r.warnings) spdlog::warn("{}", w);
      fmt::print("calibrated {} from {} of {} views spanning {:.1f} deg: method {}\n", options->out.string(),
                 r.used_files.size(), r.views.size(), r.turn_span_deg, r.chosen_method);
      for (const auto* e : {&r.paper, &r.least_squares}) {
        fmt::print("  {:<14} rms {:.4f} px  max {:.4f} px  speed {:.5f} deg/s{}\n", e->method, e->rms_px, e->max_px,
                   e->rig.angular_speed_deg_per_s, e->method == r.chosen_method ? "  (chosen)" : "");
      }
      fmt::print("  axes differ by {:.4f} deg; nominal speed {} deg/s\n", r.axis_difference_deg,
                 options->nominal_speed_deg_per_s);
      PrintViews(r.views);
      fmt::print("  seconds    detect {:.2f}, solve {:.2f}\n", r.seconds_detect, r.seconds_solve);
    };
  });
}

void RegisterCheck(CLI::App* parent, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<calibration::CheckOptions>();
  auto pattern = std::make_shared<PatternArguments>();
  CLI::App* cmd = parent->add_subcommand("check", "overlay the rig's predicted board corners on every view");
  cmd->add_option("--rig", options->rig_yml, "rig.yml from calibrate turntable")->required();
  cmd->add_option("--images", options->images_dir, "folder of turntable chessboard images")->required();
  cmd->add_option("--timestamps", options->timestamps, "timestamps.txt of those images")->required();
  AddPatternOptions(cmd, pattern.get());
  cmd->add_option("--out", options->out_dir, "folder for the overlay images (created)")->required();
  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      options->pattern = calibration::ParsePattern(pattern->pattern, pattern->square_mm);
      StderrProgress progress(flags.quiet);
      const calibration::CheckResult r = calibration::CheckCalibration(*options, progress.AsCallback());
      fmt::print("wrote {} overlays to {}: rms {:.4f} px, max {:.4f} px over the detected corners\n", r.views.size(),
                 options->out_dir.string(), r.rms_px, r.max_px);
      for (const auto& v : r.views) {
        fmt::print("  {:<32} theta {:>9.3f}  {}\n", v.file_name, v.theta_deg,
                   v.found ? fmt::format("rms {:.3f} px  max {:.3f} px", v.rms_px, v.max_px) : "board not detected");
      }
    };
  });
}

}  // namespace

void RegisterCalibrate(CLI::App& app, const GlobalFlags& flags, Action* action) {
  CLI::App* cmd = app.add_subcommand("calibrate", "camera and turntable calibration from chessboard images");
  cmd->require_subcommand(1);
  RegisterIntrinsics(cmd, flags, action);
  RegisterTurntable(cmd, flags, action);
  RegisterCheck(cmd, flags, action);
}

}  // namespace panicle3d::cli
