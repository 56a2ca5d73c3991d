#pragma once
// Board poses and corner reprojection shared by `calibrate turntable` and `calibrate
// check`: per-image solvePnP, the board fixed on the turntable seen through a rig, and
// fitting that board pose to all views.
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "panicle3d/calibration/chessboard.h"
#include "panicle3d/core/camera.h"
#include "panicle3d/core/rig.h"

namespace panicle3d::calibration {

// Camera-from-board pose of one image from its corners (cv::solvePnP, iterative LM from
// the planar homography start), with the camera's distortion.
Eigen::Isometry3d SolveBoardPose(const Camera& camera, const ChessboardPattern& pattern,
                                 const std::vector<cv::Point2f>& corners);

// Pixel positions of the pattern's corners for a camera-from-board pose.
std::vector<Eigen::Vector2d> ProjectCorners(const Camera& camera, const ChessboardPattern& pattern,
                                            const Eigen::Isometry3d& camera_from_board);

// Rotation matrix of a rotation vector (axis * angle in radians) and back.
Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& rotation_vector);
Eigen::Vector3d VectorFromRotation(const Eigen::Matrix3d& rotation);

// The rotation nearest (Frobenius) to the mean of the given rotations.
Eigen::Matrix3d MeanRotation(const std::vector<Eigen::Matrix3d>& rotations);

struct ReprojectionStats {
  double rms_px = 0;
  double max_px = 0;
  std::vector<double> per_view_rms_px;
};

// Plant-from-board pose of a board standing on the turntable that best explains the
// detected corners of all views through the rig (views[i] at turn angle thetas_deg[i]);
// started from the mean of the per-view solvePnP poses and refined by least squares.
Eigen::Isometry3d FitBoardOnTurntable(const Rig& rig, const ChessboardPattern& pattern,
                                      const std::vector<std::vector<cv::Point2f>>& corners,
                                      const std::vector<double>& thetas_deg);

// Predicted minus detected corner pixels, (x, y) per corner, view after view.
void CornerResiduals(const Rig& rig, const ChessboardPattern& pattern,
                     const std::vector<std::vector<cv::Point2f>>& corners, const std::vector<double>& thetas_deg,
                     const Eigen::Isometry3d& plant_from_board, Eigen::VectorXd* residuals);

// Corner errors of that board through the rig in every view.
ReprojectionStats TurntableReprojection(const Rig& rig, const ChessboardPattern& pattern,
                                        const std::vector<std::vector<cv::Point2f>>& corners,
                                        const std::vector<double>& thetas_deg,
                                        const Eigen::Isometry3d& plant_from_board);

}  // namespace panicle3d::calibration
