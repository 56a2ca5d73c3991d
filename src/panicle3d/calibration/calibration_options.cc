// The declared options of `calibrate intrinsics|turntable|check` (core/options.h) and
// their checks.
#include <cstdio>

#include "panicle3d/calibration/intrinsics.h"
#include "panicle3d/calibration/overlay.h"
#include "panicle3d/calibration/turntable.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/exif.h"
#include "panicle3d/core/options.h"

namespace panicle3d::calibration {

void ChessboardPattern::Declare(OptionSet& set) {
  set.Text(
      "pattern", [this] { return ToString(); },
      [this](const std::string& text) {
        int x = 0, y = 0;
        char separator = 0, extra = 0;
        if (std::sscanf(text.c_str(), "%d%c%d%c", &x, &separator, &y, &extra) != 3 ||
            (separator != 'x' && separator != 'X')) {
          ThrowOptionError("pattern", "'{}': write the inner corners as COLSxROWS, e.g. 14x9", text);
        }
        inner_x = x;
        inner_y = y;
      },
      "inner corners COLSxROWS (paper's 15x10-square board: 14x9)");
  // 0 stands for "not given": the commands cannot guess the board that was printed.
  set.Number("square_mm", &square_mm, "printed square size in mm (required)").Min(0);
}

void ChessboardPattern::Check() const {
  CheckDeclaredRanges(*this);
  if (inner_x < 2 || inner_y < 2 || inner_x > 100 || inner_y > 100) {
    ThrowOptionError("pattern", "{}x{}: give the inner corners per row and column, 2 to 100 each (e.g. 14x9)", inner_x,
                     inner_y);
  }
  if (square_mm == 0) ThrowOptionError("square_mm", "give the printed square size in mm (e.g. 30)");
}

void IntrinsicsOptions::Declare(OptionSet& set) {
  set.Path("images", &images_dir, PathRole::kInputFolder, "folder of chessboard photos");
  pattern.Declare(set);
  set.Path("out", &out, PathRole::kOutput, "camera.yml to write").NoEffectOnOutput();
  set.Int("min_views", &min_views, "fewest usable views (Zhang's method needs 3)").Min(3);
  set.Number("outlier_ratio", &outlier_ratio, "a view is dropped when its RMS exceeds this many median view RMS ...")
      .Min(1, true);
  set.Number("outlier_min_px", &outlier_min_px, "... and this many pixels").Min(0);
  set.Int("max_rounds", &max_rounds, "drop-and-solve rounds at most").Min(1);
  set.Number("min_tilt_spread_deg", &min_tilt_spread_deg,
             "boards whose planes all lie within this angle of each other leave the focal length undetermined")
      .Range(0, 90);
}

void IntrinsicsOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (images_dir.empty()) ThrowOptionError("images", "give the folder of chessboard photos");
  pattern.Check();
}

void TurntableOptions::Declare(OptionSet& set) {
  set.Path("images", &images_dir, PathRole::kInputFolder, "folder of turntable chessboard images");
  set.Path("timestamps", &timestamps, PathRole::kInputFile,
           "timestamps.txt of those images, or exif: the capture times in their EXIF")
      .Keyword(kExifTimestamps);
  set.Path("camera", &camera_yml, PathRole::kInputFile, "camera.yml from calibrate intrinsics");
  pattern.Declare(set);
  set.Number("speed_deg_s", &nominal_speed_deg_per_s,
             "nominal signed turntable speed, deg/s (paper: 2); warns if the estimate differs by more than "
             "`speed_warning_fraction`");
  set.Number("table_offset_mm", &table_offset_mm,
             "height of the board's lowest inner corner row above the turntable top");
  set.Path("out", &out, PathRole::kOutput, "rig.yml to write").NoEffectOnOutput();
  set.Int("min_views", &min_views, "fewest images with a detected board").Min(3);
  set.Number("min_turn_deg", &min_turn_deg, "smallest turn the usable views must span, deg").Positive();
  set.Number("speed_warning_fraction", &speed_warning_fraction,
             "warn when the estimated speed differs from the nominal one by more than this share")
      .Positive();
  set.Number("max_angle_residual_deg", &max_angle_residual_deg,
             "a view further off the constant-speed fit than this is a timestamps error, deg")
      .Positive();
}

void TurntableOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (images_dir.empty()) ThrowOptionError("images", "give the folder of turntable chessboard images");
  if (timestamps.empty()) ThrowOptionError("timestamps", "give the capture times of the turntable images");
  if (camera_yml.empty()) ThrowOptionError("camera", "give camera.yml from `panicle3d calibrate intrinsics`");
  pattern.Check();
  if (nominal_speed_deg_per_s == 0) {
    ThrowOptionError("speed_deg_s", "give the turntable's signed nominal speed (paper: 2)");
  }
}

void CheckOptions::Declare(OptionSet& set) {
  set.Path("rig", &rig_yml, PathRole::kInputFile, "rig.yml from calibrate turntable");
  set.Path("images", &images_dir, PathRole::kInputFolder, "folder of turntable chessboard images");
  set.Path("timestamps", &timestamps, PathRole::kInputFile,
           "timestamps.txt of those images, or exif: the capture times in their EXIF")
      .Keyword(kExifTimestamps);
  pattern.Declare(set);
  set.Path("out", &out_dir, PathRole::kOutput, "folder for the overlay images (created)").NoEffectOnOutput();
}

void CheckOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (rig_yml.empty()) ThrowOptionError("rig", "give rig.yml from `panicle3d calibrate turntable`");
  if (images_dir.empty()) ThrowOptionError("images", "give the folder of turntable chessboard images");
  if (timestamps.empty()) ThrowOptionError("timestamps", "give the capture times of those images");
  if (out_dir.empty()) ThrowOptionError("out", "give a folder for the overlay images");
  pattern.Check();
}

}  // namespace panicle3d::calibration
