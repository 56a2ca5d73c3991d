#include "panicle3d/calibration/board_pose.h"

#include <cmath>

#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>

#include "panicle3d/calibration/least_squares.h"
#include "panicle3d/core/error.h"

namespace panicle3d::calibration {

Eigen::Isometry3d SolveBoardPose(const Camera& camera, const ChessboardPattern& pattern,
                                 const std::vector<cv::Point2f>& corners) {
  const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const cv::Matx<double, 1, 5> dist(camera.k1, camera.k2, camera.p1, camera.p2, camera.k3);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(pattern.ObjectPoints(), corners, K, dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE)) {
    ThrowInternalError("solvePnP failed on a detected {} chessboard", pattern.ToString());
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = RotationFromVector({rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2)});
  pose.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return pose;
}

std::vector<Eigen::Vector2d> ProjectCorners(const Camera& camera, const ChessboardPattern& pattern,
                                            const Eigen::Isometry3d& camera_from_board) {
  std::vector<Eigen::Vector2d> pixels;
  pixels.reserve(pattern.CornerCount());
  for (int k = 0; k < pattern.CornerCount(); ++k) {
    pixels.push_back(camera.Project(camera_from_board * pattern.ObjectPoint(k)));
  }
  return pixels;
}

Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

Eigen::Vector3d VectorFromRotation(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd aa(rotation);
  return aa.axis() * aa.angle();
}

Eigen::Matrix3d MeanRotation(const std::vector<Eigen::Matrix3d>& rotations) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const auto& r : rotations) sum += r;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

namespace {

Eigen::Isometry3d BoardFromParameters(const Eigen::Isometry3d& start, const Eigen::VectorXd& x) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = RotationFromVector(x.head<3>()) * start.linear();
  pose.translation() = start.translation() + x.segment<3>(3);
  return pose;
}

}  // namespace

void CornerResiduals(const Rig& rig, const ChessboardPattern& pattern,
                     const std::vector<std::vector<cv::Point2f>>& corners, const std::vector<double>& thetas_deg,
                     const Eigen::Isometry3d& plant_from_board, Eigen::VectorXd* residuals) {
  residuals->resize(Eigen::Index(corners.size()) * pattern.CornerCount() * 2);
  Eigen::Index r = 0;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const Eigen::Isometry3d camera_from_board = rig.CameraFromPlant(thetas_deg[i]) * plant_from_board;
    for (int k = 0; k < pattern.CornerCount(); ++k) {
      const Eigen::Vector2d p = rig.camera.Project(camera_from_board * pattern.ObjectPoint(k));
      (*residuals)(r++) = p.x() - corners[i][k].x;
      (*residuals)(r++) = p.y() - corners[i][k].y;
    }
  }
}

Eigen::Isometry3d FitBoardOnTurntable(const Rig& rig, const ChessboardPattern& pattern,
                                      const std::vector<std::vector<cv::Point2f>>& corners,
                                      const std::vector<double>& thetas_deg) {
  std::vector<Eigen::Matrix3d> rotations;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const Eigen::Isometry3d plant_from_board =
        rig.CameraFromPlant(thetas_deg[i]).inverse() * SolveBoardPose(rig.camera, pattern, corners[i]);
    rotations.push_back(plant_from_board.linear());
    translation += plant_from_board.translation();
  }
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.linear() = MeanRotation(rotations);
  start.translation() = translation / double(corners.size());
  const LeastSquaresResult fit = MinimizeLeastSquares(
      [&](const Eigen::VectorXd& x, Eigen::VectorXd* r) {
        CornerResiduals(rig, pattern, corners, thetas_deg, BoardFromParameters(start, x), r);
      },
      Eigen::VectorXd::Zero(6));
  return BoardFromParameters(start, fit.x);
}

ReprojectionStats TurntableReprojection(const Rig& rig, const ChessboardPattern& pattern,
                                        const std::vector<std::vector<cv::Point2f>>& corners,
                                        const std::vector<double>& thetas_deg,
                                        const Eigen::Isometry3d& plant_from_board) {
  Eigen::VectorXd r;
  CornerResiduals(rig, pattern, corners, thetas_deg, plant_from_board, &r);
  ReprojectionStats stats;
  const int n = pattern.CornerCount();
  double total = 0;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    double view = 0;
    for (int k = 0; k < n; ++k) {
      const double e2 = r.segment<2>(Eigen::Index((i * n + k) * 2)).squaredNorm();
      view += e2;
      stats.max_px = std::max(stats.max_px, std::sqrt(e2));
    }
    total += view;
    stats.per_view_rms_px.push_back(std::sqrt(view / n));
  }
  stats.rms_px = corners.empty() ? 0.0 : std::sqrt(total / double(corners.size() * n));
  return stats;
}

}  // namespace panicle3d::calibration
