#pragma once
// The geometric steps of CalibrateTurntable (turntable.h): axis directions, angles, the
// circle of the board's trajectory, the speed fit and the checks on the result. Internal
// to calibration/ and its tests.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "panicle3d/calibration/turntable.h"

namespace panicle3d::calibration {

// One usable view: its capture time and the solvePnP camera-from-board pose.
struct BoardView {
  std::string file_name;
  double time_ms = 0;
  std::vector<cv::Point2f> corners;
  Eigen::Isometry3d camera_from_board;
};

// The paper's axis: the direction of least variance of the board origins (camera frame),
// which move on a circle in a plane normal to the axis; turned to image-up (y <= 0).
Eigen::Vector3d MinimumVarianceAxis(const std::vector<Eigen::Vector3d>& origins);

// The least-squares axis: the angle-weighted mean rotation vector of the relative
// rotations R_i R_0^T, each turned to the side of `reference`; `reference` itself when
// the rotations cancel out.
Eigen::Vector3d MeanRotationAxis(const std::vector<BoardView>& views, const Eigen::Vector3d& reference);

// Signed angles since view 0 about `axis`, unwrapped with a speed taken from consecutive
// views (the median of their wrapped steps), so that gaps (the board's back side) are
// bridged.
std::vector<double> UnwrappedAngles(const std::vector<BoardView>& views, const Eigen::Vector3d& axis);

// Centre of the circle through the points' projections on the plane normal to `axis`
// (algebraic least-squares fit), at the points' mean height along the axis.
Eigen::Vector3d CircleCentre(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& axis);

// Least-squares slope of angle (deg) against time (s), with an intercept.
double FitSpeed(const std::vector<double>& times_s, const std::vector<double>& angles_deg, double* intercept);

// Seconds since the first view, per view.
std::vector<double> SecondsSinceFirst(const std::vector<BoardView>& views);

// The angle between the largest and the smallest of `angles_deg`; throws InputError when
// below options.min_turn_deg (the axis is then ill-conditioned).
double CheckTurnSpan(const std::vector<double>& angles_deg, const TurntableOptions& options);

// Throws InputError naming the view and the timestamps file when a view's angle in
// `estimate` is more than options.max_angle_residual_deg off the constant-speed line of
// angle against capture time at the estimate's speed.
void CheckAnglesFollowTimes(const std::vector<BoardView>& views, const AxisEstimate& estimate,
                            const TurntableOptions& options);

// The warning for an estimated speed further than options.speed_warning_fraction from
// the nominal one, if it is.
std::optional<std::string> SpeedWarning(double estimated_deg_per_s, const TurntableOptions& options);

}  // namespace panicle3d::calibration
