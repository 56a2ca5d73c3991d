#pragma once
// The steps of CalibrateIntrinsics (intrinsics.h) worth checking on their own: the
// outlier rule between solves, the tilt spread of the boards and the camera from
// calibrateCamera's matrices. Internal to calibration/ and its tests.
#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

#include "panicle3d/calibration/intrinsics.h"
#include "panicle3d/core/statistics.h"

namespace panicle3d::calibration {

using panicle3d::Median;  // core/statistics.h

// The views to drop after a solve: those whose RMS exceeds the threshold
// max(outlier_ratio x median RMS, outlier_min_px). `outliers` are positions in `errors`.
struct OutlierVerdict {
  double threshold = 0;
  std::vector<std::size_t> outliers;
};
OutlierVerdict FindOutliers(const std::vector<double>& errors, const IntrinsicsOptions& options);

// The largest angle (deg) between two boards' planes (their normals) over the views,
// from calibrateCamera's rotation vectors.
double LargestAngleBetweenBoards(const std::vector<cv::Mat>& rvecs);

// The camera of calibrateCamera's camera matrix K and distortion coefficients (k1 k2 p1
// p2 [k3]; k3 = 0 when only four are given) for images of `size`.
Camera CameraFromCalibration(const cv::Size& size, const cv::Mat& K, const cv::Mat& dist);

}  // namespace panicle3d::calibration
