#pragma once
// `panicle3d calibrate turntable`: the rotation axis and the camera-from-world transform
// (docs/formats.md#units-and-frames) from a chessboard standing on the turntable over
// (part of) a turn.
//
// Two estimates are made from the per-image board poses (solvePnP) and the better one by
// corner reprojection RMS is kept:
//  - "paper" (section 2.5): the axis is the direction of minimum variance of the board's
//    translation vectors (their trajectory is a circle in a plane normal to the axis),
//    through the centre of that circle; the per-view angles are the rotation-vector
//    angles of the relative board rotations about that axis; no refinement.
//  - "least-squares": the axis is the angle-weighted mean of the rotation vectors of
//    the relative rotations R_i R_0^T, the axis point the centre of a circle fitted to
//    the board-origin trajectory; then axis, board pose on the table and every view's
//    angle are refined jointly over all corner reprojections (Levenberg-Marquardt).
//
// The world frame: +Z along the axis, pointing to image-up (the camera is assumed
// upright); X such that the camera centre lies in the X-Z half-plane x > 0; the origin on
// the axis at the turntable's top surface. The board alone cannot show where the table
// top is, so it is put `table_offset_mm` below the height of the board's lowest inner
// corner (heights along the axis do not change as the table turns): measure the height of
// that corner row above the table and pass it, or accept the default 0.
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "panicle3d/calibration/chessboard.h"
#include "panicle3d/calibration/intrinsics.h"
#include "panicle3d/core/progress.h"
#include "panicle3d/core/rig.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::calibration {

struct TurntableOptions {
  std::filesystem::path images_dir;       // the board on the turntable
  std::filesystem::path timestamps;       // capture times of those images
  std::filesystem::path camera_yml;       // camera.yml from `calibrate intrinsics`
  ChessboardPattern pattern{14, 9, 0.0};  // the square size must be given (0 until it is)
  double nominal_speed_deg_per_s = 2.0;   // paper: 2 deg/s; warned about if off by > 1 %
  double table_offset_mm = 0.0;           // lowest inner corner row above the table top
  std::filesystem::path out = "rig.yml";  // empty: nothing written
  int min_views = 5;                      // fewest images with a detected board
  double min_turn_deg = 90.0;             // smallest turn the usable views must span
  double speed_warning_fraction = 0.01;   // warn when the estimated speed differs more than this
  double max_angle_residual_deg = 2.0;    // a view further off the constant-speed fit is a timestamps error

  void Declare(OptionSet& set);
  void Check() const;
};

struct AxisEstimate {
  std::string method;                   // "paper" or "least-squares"
  Rig rig;                              // rig (docs/formats.md#rig-keys) with this estimate's axis and speed
  std::vector<double> view_angles_deg;  // per usable view, turn angle since the first usable view
  double rms_px = 0;                    // corner reprojection RMS over all usable views
  double max_px = 0;                    // largest corner error
  std::vector<double> view_rms_px;      // per usable view
};

struct TurntableResult {
  Rig rig;  // the chosen estimate's rig (written to options.out)
  std::string chosen_method;
  AxisEstimate paper, least_squares;
  std::vector<CalibrationView> views;    // every image in capture order
  std::vector<std::string> used_files;   // usable views, capture order
  std::vector<double> used_times_ms;     // their capture times
  double turn_span_deg = 0;              // angle covered by the usable views
  double axis_difference_deg = 0;        // angle between the two methods' axes
  double estimated_speed_deg_per_s = 0;  // chosen method, fitted over angles vs times
  std::vector<std::string> warnings;
  double seconds_detect = 0, seconds_solve = 0;
};

// Throws InputError for a bad timestamps file (missing image, absent file, duplicate
// time), fewer than min_views usable images, images of another size than the camera, a
// turn below min_turn_deg (axis ill-conditioned), or angles that do not follow the
// capture times; nothing is written then.
TurntableResult CalibrateTurntable(const TurntableOptions& options, const ProgressCallback& progress = {});

}  // namespace panicle3d::calibration
