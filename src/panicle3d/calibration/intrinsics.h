#pragma once
// `panicle3d calibrate intrinsics`: Zhang's method (paper section 2.5) on close-up
// chessboard photos: corners, cv::calibrateCamera with k1 k2 p1 p2 k3, views whose error
// is far above the rest dropped and the camera solved again.
#include <filesystem>
#include <string>
#include <vector>

#include "panicle3d/calibration/chessboard.h"
#include "panicle3d/core/camera.h"
#include "panicle3d/core/progress.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::calibration {

struct IntrinsicsOptions {
  std::filesystem::path images_dir;  // every image in it is a calibration view
  // The paper's board has 14x9 inner corners; the square size must be given (0 until it is).
  ChessboardPattern pattern{14, 9, 0.0};
  std::filesystem::path out = "camera.yml";  // empty: nothing written
  int min_views = 5;                         // fewer usable views than this is an error
  double outlier_ratio = 3.0;                // a view is dropped when its RMS > ratio x the median view RMS ...
  double outlier_min_px = 0.5;               // ... and above this many pixels (no dropping of 0.2 px vs 0.07 px)
  int max_rounds = 5;                        // drop-and-resolve rounds at most
  // Boards whose planes all lie within this angle of each other leave the focal length
  // undetermined (Zhang's method needs the board tilted in different directions): an
  // error rather than a plausible-looking camera. Copies of one photo give 0.
  double min_tilt_spread_deg = 5.0;

  void Declare(OptionSet& set);
  void Check() const;
};

struct CalibrationView {
  std::string file_name;
  bool used = false;
  std::string reason;  // why skipped or dropped; empty when used
  double rms_px = -1;  // reprojection RMS of this view in the last solve it took part in; -1 if none
};

struct IntrinsicsResult {
  Camera camera;
  double rms_px = 0;                   // over all corners of the used views
  std::vector<CalibrationView> views;  // in file-name order
  int used_views = 0;
  int rounds = 0;  // calibrateCamera solves
  double seconds_detect = 0, seconds_solve = 0;
};

// Throws InputError for fewer than min_views usable images (naming how many and which
// failed), boards that are never tilted apart (min_tilt_spread_deg), images of different
// sizes, or a missing/unreadable folder. Writes options.out atomically (camera.yml,
// docs/formats.md#camera-keys, plus per-view errors) only on success.
IntrinsicsResult CalibrateIntrinsics(const IntrinsicsOptions& options, const ProgressCallback& progress = {});

// camera.yml (docs/formats.md#camera-keys) with the RMS, and per_view_errors: a list of
// {image, rms_px, used[, reason]}; written atomically.
void WriteCalibratedCameraYaml(const std::filesystem::path& path, const IntrinsicsResult& result);

}  // namespace panicle3d::calibration
