// The steps of the intrinsic calibration around calibrateCamera: the outlier rule, the
// boards' tilt spread and the camera from OpenCV's matrices, on values worked out by hand.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "panicle3d/calibration/intrinsics_steps.h"

namespace panicle3d::calibration {
namespace {

cv::Mat RotationVector(double angle_deg, const cv::Vec3d& axis) {
  return cv::Mat(cv::Vec3d(axis * (angle_deg * M_PI / 180.0 / cv::norm(axis))));
}

TEST(CalibrationIntrinsicsSteps, MedianOfOddAndEvenCounts) {
  EXPECT_EQ(Median({3, 1, 2}), 2.0);
  EXPECT_EQ(Median({4, 1, 3, 2}), 2.5);
  EXPECT_EQ(Median({7}), 7.0);
}

TEST(CalibrationIntrinsicsSteps, OutliersAreFarAboveTheMedianAndAboveTheFloor) {
  IntrinsicsOptions options;  // ratio 3, floor 0.5 px
  const OutlierVerdict verdict = FindOutliers({0.30, 0.35, 0.32, 2.0, 0.31, 0.97}, options);
  EXPECT_DOUBLE_EQ(verdict.threshold, 3 * 0.335);              // median of six: (0.32 + 0.35) / 2
  EXPECT_EQ(verdict.outliers, (std::vector<std::size_t>{3}));  // 0.97 is below 1.005
  // Small errors: the floor keeps 0.4 px among 0.1 px views.
  const OutlierVerdict small = FindOutliers({0.10, 0.12, 0.40}, options);
  EXPECT_EQ(small.threshold, 0.5);
  EXPECT_TRUE(small.outliers.empty());
  options.outlier_min_px = 0.2;
  EXPECT_EQ(FindOutliers({0.10, 0.12, 0.40}, options).outliers, (std::vector<std::size_t>{2}));
}

TEST(CalibrationIntrinsicsSteps, TiltSpreadIsTheLargestAngleBetweenBoardPlanes) {
  const cv::Vec3d x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
  EXPECT_NEAR(LargestAngleBetweenBoards({RotationVector(0, x), RotationVector(30, x), RotationVector(-20, x)}), 50.0,
              1e-9);
  EXPECT_NEAR(LargestAngleBetweenBoards({RotationVector(25, x), RotationVector(40, y)}),
              std::acos(std::cos(25 * M_PI / 180) * std::cos(40 * M_PI / 180)) * 180 / M_PI, 1e-9);
  // Turning a board in its own plane leaves its normal: no spread.
  EXPECT_NEAR(LargestAngleBetweenBoards({RotationVector(10, z), RotationVector(70, z)}), 0.0, 1e-6);
  EXPECT_EQ(LargestAngleBetweenBoards({RotationVector(10, x)}), 0.0);
}

TEST(CalibrationIntrinsicsSteps, CameraTakesOpenCvsMatrices) {
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 1000, 0, 321.5, 0, 1001, 239.5, 0, 0, 1);
  const cv::Mat five = (cv::Mat_<double>(1, 5) << -0.1, 0.02, 0.001, -0.002, 0.005);
  const Camera c = CameraFromCalibration({640, 480}, K, five);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_EQ(c.fx, 1000);
  EXPECT_EQ(c.fy, 1001);
  EXPECT_EQ(c.cx, 321.5);
  EXPECT_EQ(c.cy, 239.5);
  EXPECT_EQ(c.k1, -0.1);
  EXPECT_EQ(c.k2, 0.02);
  EXPECT_EQ(c.p1, 0.001);
  EXPECT_EQ(c.p2, -0.002);
  EXPECT_EQ(c.k3, 0.005);
  const cv::Mat four = (cv::Mat_<double>(4, 1) << -0.1, 0.02, 0.001, -0.002);
  EXPECT_EQ(CameraFromCalibration({640, 480}, K, four).k3, 0.0);
}

}  // namespace
}  // namespace panicle3d::calibration
