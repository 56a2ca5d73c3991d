#include "panicle3d/calibration/intrinsics.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>

#include "panicle3d/calibration/intrinsics_steps.h"
#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/rig_io.h"

namespace panicle3d::calibration {
namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

std::string FailedList(const std::vector<CalibrationView>& views) {
  std::vector<std::string> failed;
  for (const auto& v : views) {
    if (!v.used) failed.push_back(v.file_name + " (" + v.reason + ")");
  }
  return FirstFewViews(failed);
}

// Throws InputError for fewer than options.min_views boards found.
void RequireUsableViews(const std::vector<DetectedBoard>& boards, const IntrinsicsOptions& options,
                        const std::vector<CalibrationView>& views) {
  const auto usable = std::count_if(boards.begin(), boards.end(), [](const DetectedBoard& b) { return b.found; });
  if (usable < options.min_views) {
    ThrowInputError("{}: only {} of {} images show a {} chessboard (need {}); failed: {}; check `pattern` (inner "
                    "corners) or add photos",
                    options.images_dir.string(), usable, boards.size(), options.pattern.ToString(), options.min_views,
                    FailedList(views));
  }
}

// One calibrateCamera solve over the used views.
struct Solve {
  double rms_px = 0;
  cv::Mat K, dist;
  double tilt_spread_deg = 0;
  std::vector<std::size_t> index;  // the views solved over
  std::vector<double> errors;      // their RMS, also recorded in the views
};
Solve SolveUsedViews(const std::vector<DetectedBoard>& boards, const ChessboardPattern& pattern, const cv::Size& size,
                     std::vector<CalibrationView>* views) {
  const std::vector<cv::Point3f> object = pattern.ObjectPoints();
  Solve solve;
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  for (std::size_t i = 0; i < boards.size(); ++i) {
    if (!(*views)[i].used) continue;
    object_points.push_back(object);
    image_points.push_back(boards[i].corners);
    solve.index.push_back(i);
  }
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_intrinsic, std_extrinsic, per_view;
  solve.rms_px = cv::calibrateCamera(object_points, image_points, size, solve.K, solve.dist, rvecs, tvecs,
                                     std_intrinsic, std_extrinsic, per_view, 0,
                                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  solve.tilt_spread_deg = LargestAngleBetweenBoards(rvecs);
  for (std::size_t j = 0; j < solve.index.size(); ++j) {
    (*views)[solve.index[j]].rms_px = per_view.at<double>(int(j));
    solve.errors.push_back(per_view.at<double>(int(j)));
  }
  return solve;
}

// Solves, drops the outliers and solves again until none is left, options.max_rounds
// solves are done or dropping would leave fewer than options.min_views views.
Solve SolveDroppingOutliers(const std::vector<DetectedBoard>& boards, const IntrinsicsOptions& options,
                            IntrinsicsResult* result) {
  const cv::Size size = boards.front().image_size;
  for (int round = 1;; ++round) {
    Solve solve = SolveUsedViews(boards, options.pattern, size, &result->views);
    result->rms_px = solve.rms_px;
    result->rounds = round;
    const OutlierVerdict verdict = FindOutliers(solve.errors, options);
    if (verdict.outliers.empty() || round >= options.max_rounds ||
        int(solve.index.size() - verdict.outliers.size()) < options.min_views) {
      return solve;
    }
    for (const std::size_t j : verdict.outliers) {
      CalibrationView& view = result->views[solve.index[j]];
      view.used = false;
      view.reason = fmt::format("dropped: {:.2f} px > {:.2f} px (outlier)", view.rms_px, verdict.threshold);
    }
  }
}

// Throws InputError when the boards were never tilted apart: the focal length is then
// undetermined.
void RequireTiltSpread(double tilt_spread_deg, int used_views, const IntrinsicsOptions& options) {
  if (tilt_spread_deg < options.min_tilt_spread_deg) {
    ThrowInputError("{}: the {} boards are all seen at nearly the same angle (planes within {:.1f} deg of each "
                    "other), which leaves the focal length undetermined; add photos with the board tilted "
                    "left/right and up/down by 20-45 deg",
                    options.images_dir.string(), used_views, tilt_spread_deg);
  }
}

}  // namespace

OutlierVerdict FindOutliers(const std::vector<double>& errors, const IntrinsicsOptions& options) {
  OutlierVerdict verdict;
  verdict.threshold = std::max(options.outlier_ratio * Median(errors), options.outlier_min_px);
  for (std::size_t j = 0; j < errors.size(); ++j) {
    if (errors[j] > verdict.threshold) verdict.outliers.push_back(j);
  }
  return verdict;
}

double LargestAngleBetweenBoards(const std::vector<cv::Mat>& rvecs) {
  std::vector<cv::Vec3d> normals;
  for (const cv::Mat& rvec : rvecs) {
    cv::Matx33d rotation;
    cv::Rodrigues(rvec, rotation);
    normals.emplace_back(rotation(0, 2), rotation(1, 2), rotation(2, 2));
  }
  double largest = 0;
  for (std::size_t a = 0; a < normals.size(); ++a) {
    for (std::size_t b = a + 1; b < normals.size(); ++b) {
      const double cosine = std::clamp(normals[a].dot(normals[b]), -1.0, 1.0);
      largest = std::max(largest, std::acos(cosine) * 180.0 / M_PI);
    }
  }
  return largest;
}

Camera CameraFromCalibration(const cv::Size& size, const cv::Mat& K, const cv::Mat& dist) {
  Camera c;
  c.width = size.width;
  c.height = size.height;
  c.fx = K.at<double>(0, 0);
  c.fy = K.at<double>(1, 1);
  c.cx = K.at<double>(0, 2);
  c.cy = K.at<double>(1, 2);
  const double* d = dist.ptr<double>();
  c.k1 = d[0];
  c.k2 = d[1];
  c.p1 = d[2];
  c.p2 = d[3];
  c.k3 = dist.total() > 4 ? d[4] : 0.0;
  return c;
}

IntrinsicsResult CalibrateIntrinsics(const IntrinsicsOptions& options, const ProgressCallback& progress) {
  options.Check();
  IntrinsicsResult result;
  auto start = Clock::now();
  const std::vector<DetectedBoard> boards =
      DetectChessboards(ListImages(options.images_dir), options.pattern, progress);
  RequireSameImageSize(boards);
  result.seconds_detect = SecondsSince(start);
  for (const auto& b : boards) result.views.push_back({b.file_name, b.found, b.reason, -1});
  RequireUsableViews(boards, options, result.views);

  start = Clock::now();
  const Solve solve = SolveDroppingOutliers(boards, options, &result);
  result.seconds_solve = SecondsSince(start);
  result.used_views =
      int(std::count_if(result.views.begin(), result.views.end(), [](const CalibrationView& v) { return v.used; }));
  RequireTiltSpread(solve.tilt_spread_deg, result.used_views, options);
  result.camera = CameraFromCalibration(boards.front().image_size, solve.K, solve.dist);
  result.camera.Check("calibrated camera");
  if (!options.out.empty()) WriteCalibratedCameraYaml(options.out, result);
  return result;
}

void WriteCalibratedCameraYaml(const std::filesystem::path& path, const IntrinsicsResult& result) {
  const Camera& c = result.camera;
  c.Check(path.string());
  cv::FileStorage storage(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  storage << "image_width" << c.width << "image_height" << c.height;
  storage << "camera_matrix" << cv::Mat(cv::Matx33d(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1));
  storage << "distortion_coefficients" << cv::Mat(cv::Matx<double, 1, 5>(c.k1, c.k2, c.p1, c.p2, c.k3));
  storage << "rms_reprojection_error_px" << result.rms_px;
  storage << "views_used" << result.used_views;
  storage << "per_view_errors"
          << "[";
  for (const auto& v : result.views) {
    storage << "{"
            << "image" << v.file_name << "used" << int(v.used) << "rms_px" << v.rms_px;
    if (!v.reason.empty()) storage << "reason" << v.reason;
    storage << "}";
  }
  storage << "]";
  WriteBytesAtomically(path, storage.releaseAndGetString());
}

}  // namespace panicle3d::calibration
