// panicle3d calibrate intrinsics|turntable|check: the calibration library with the
// declared options of its Options structs, and the result tables.
#include <memory>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/calibration/intrinsics.h"
#include "panicle3d/calibration/overlay.h"
#include "panicle3d/calibration/turntable.h"

namespace panicle3d::cli {
namespace {

void PrintViews(const std::vector<calibration::CalibrationView>& views) {
  fmt::print("  {:<32} {:<8} {:>9}  {}\n", "view", "status", "rms px", "reason");
  for (const auto& v : views) {
    fmt::print("  {:<32} {:<8} {:>9}  {}\n", v.file_name, v.used ? "used" : "skipped",
               v.rms_px >= 0 ? fmt::format("{:.3f}", v.rms_px) : "-", v.reason);
  }
}

void RegisterIntrinsics(CLI::App* parent, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<calibration::IntrinsicsOptions>();
  CLI::App* cmd = parent->add_subcommand("intrinsics", "camera intrinsics from close-up chessboard photos (Zhang)");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);
  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "calibrate intrinsics");
        StderrProgress progress(flags.quiet);
        const calibration::IntrinsicsResult r = calibration::CalibrateIntrinsics(*options, progress.AsCallback());
        const Camera& c = r.camera;
        fmt::print("calibrated {} from {} of {} views ({} solve(s)): RMS {:.3f} px\n", options->out.string(),
                   r.used_views, r.views.size(), r.rounds, r.rms_px);
        fmt::print("  fx {:.3f}  fy {:.3f}  cx {:.3f}  cy {:.3f}  ({}x{})\n", c.fx, c.fy, c.cx, c.cy, c.width,
                   c.height);
        fmt::print("  k1 {:.6f}  k2 {:.6f}  p1 {:.6f}  p2 {:.6f}  k3 {:.6f}\n", c.k1, c.k2, c.p1, c.p2, c.k3);
        PrintViews(r.views);
        fmt::print("  seconds    detect {:.2f}, solve {:.2f}\n", r.seconds_detect, r.seconds_solve);
      });
    };
  });
}

void RegisterTurntable(CLI::App* parent, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<calibration::TurntableOptions>();
  CLI::App* cmd = parent->add_subcommand("turntable", "rotation axis and camera-from-world pose from a board on the "
                                                      "turntable");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);
  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "calibrate turntable");
        StderrProgress progress(flags.quiet);
        const calibration::TurntableResult r = calibration::CalibrateTurntable(*options, progress.AsCallback());
        for (const auto& w : r.warnings) spdlog::warn("{}", WithFlagNames(w, set));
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
      });
    };
  });
}

void RegisterCheck(CLI::App* parent, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<calibration::CheckOptions>();
  CLI::App* cmd = parent->add_subcommand("check", "overlay the rig's predicted board corners on every view");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);
  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "calibrate check");
        StderrProgress progress(flags.quiet);
        const calibration::CheckResult r = calibration::CheckCalibration(*options, progress.AsCallback());
        fmt::print("wrote {} overlays to {}: rms {:.4f} px, max {:.4f} px over the detected corners\n", r.views.size(),
                   options->out_dir.string(), r.rms_px, r.max_px);
        for (const auto& v : r.views) {
          fmt::print("  {:<32} theta {:>9.3f}  {}\n", v.file_name, v.theta_deg,
                     v.found ? fmt::format("rms {:.3f} px  max {:.3f} px", v.rms_px, v.max_px) : "board not detected");
        }
      });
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
