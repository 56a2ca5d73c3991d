#pragma once
// `panicle3d calibrate check`: shows how well rig.yml explains a turntable chessboard
// sequence. One rigid board pose on the turntable is fitted to all detected views through
// the rig and the timestamps (the rig itself is not changed), then every view gets an
// overlay: detected corners (green circles) and the rig's prediction (red crosses).
#include <filesystem>
#include <string>
#include <vector>

#include "panicle3d/calibration/chessboard.h"
#include "panicle3d/core/progress.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::calibration {

struct CheckOptions {
  std::filesystem::path rig_yml;          // rig.yml from `calibrate turntable`
  std::filesystem::path images_dir;       // the turntable board sequence
  std::filesystem::path timestamps;       // capture times of those images
  ChessboardPattern pattern{14, 9, 0.0};  // the square size must be given (0 until it is)
  std::filesystem::path out_dir;          // one overlay JPEG per view (created)

  void Declare(OptionSet& set);
  void Check() const;
};

struct CheckView {
  std::string file_name;
  std::filesystem::path overlay;  // written image
  double theta_deg = 0;
  bool found = false;
  double rms_px = -1;  // detected vs predicted corners; -1 when not detected
  double max_px = -1;
};

struct CheckResult {
  std::vector<CheckView> views;  // capture order
  double rms_px = 0;             // over all detected corners
  double max_px = 0;
};

// Throws InputError for the bad inputs of CalibrateTurntable and when fewer than one
// view shows the board.
CheckResult CheckCalibration(const CheckOptions& options, const ProgressCallback& progress = {});

}  // namespace panicle3d::calibration
