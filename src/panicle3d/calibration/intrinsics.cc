#include "panicle3d/calibration/intrinsics.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/rig_io.h"

namespace panicle3d::calibration {
namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

std::string FailedList(const std::vector<CalibrationView>& views) {
  std::vector<std::string> failed;
  for (const auto& v : views) {
    if (!v.used) failed.push_back(v.file_name + " (" + v.reason + ")");
  }
  return FirstFewViews(failed);
}

// The largest angle between two boards' planes (their normals) over the views.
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

}  // namespace

IntrinsicsResult CalibrateIntrinsics(const IntrinsicsOptions& options, const ProgressCallback& progress) {
  options.Check();
  IntrinsicsResult result;
  auto start = Clock::now();
  const std::vector<DetectedBoard> boards = DetectChessboards(ListImages(options.images_dir), options.pattern,
                                                              progress);
  RequireSameImageSize(boards);
  result.seconds_detect = SecondsSince(start);
  for (const auto& b : boards) result.views.push_back({b.file_name, b.found, b.reason, -1});

  const auto usable = std::count_if(boards.begin(), boards.end(), [](const DetectedBoard& b) { return b.found; });
  if (usable < options.min_views) {
    ThrowInputError("{}: only {} of {} images show a {} chessboard (need {}); failed: {}; check `pattern` (inner "
                    "corners) or add photos",
                    options.images_dir.string(), usable, boards.size(), options.pattern.ToString(), options.min_views,
                    FailedList(result.views));
  }

  start = Clock::now();
  const cv::Size size = boards.front().image_size;
  const std::vector<cv::Point3f> object = options.pattern.ObjectPoints();
  cv::Mat K, dist;
  double tilt_spread_deg = 0;
  for (int round = 1;; ++round) {
    std::vector<std::vector<cv::Point3f>> object_points;
    std::vector<std::vector<cv::Point2f>> image_points;
    std::vector<std::size_t> index;
    for (std::size_t i = 0; i < boards.size(); ++i) {
      if (!result.views[i].used) continue;
      object_points.push_back(object);
      image_points.push_back(boards[i].corners);
      index.push_back(i);
    }
    std::vector<cv::Mat> rvecs, tvecs;
    cv::Mat std_intrinsic, std_extrinsic, per_view;
    K = cv::Mat();
    dist = cv::Mat();
    result.rms_px = cv::calibrateCamera(object_points, image_points, size, K, dist, rvecs, tvecs, std_intrinsic,
                                        std_extrinsic, per_view, 0,
                                        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
    result.rounds = round;
    tilt_spread_deg = LargestAngleBetweenBoards(rvecs);
    std::vector<double> errors;
    for (std::size_t j = 0; j < index.size(); ++j) {
      result.views[index[j]].rms_px = per_view.at<double>(int(j));
      errors.push_back(per_view.at<double>(int(j)));
    }
    const double threshold = std::max(options.outlier_ratio * Median(errors), options.outlier_min_px);
    std::vector<std::size_t> outliers;
    for (std::size_t j = 0; j < index.size(); ++j) {
      if (errors[j] > threshold) outliers.push_back(index[j]);
    }
    if (outliers.empty() || round >= options.max_rounds ||
        int(index.size() - outliers.size()) < options.min_views) {
      break;
    }
    for (std::size_t i : outliers) {
      result.views[i].used = false;
      result.views[i].reason = fmt::format("dropped: {:.2f} px > {:.2f} px (outlier)", result.views[i].rms_px,
                                           threshold);
    }
  }
  result.seconds_solve = SecondsSince(start);
  result.used_views = int(std::count_if(result.views.begin(), result.views.end(),
                                        [](const CalibrationView& v) { return v.used; }));
  if (tilt_spread_deg < options.min_tilt_spread_deg) {
    ThrowInputError("{}: the {} boards are all seen at nearly the same angle (planes within {:.1f} deg of each "
                    "other), which leaves the focal length undetermined; add photos with the board tilted "
                    "left/right and up/down by 20-45 deg",
                    options.images_dir.string(), result.used_views, tilt_spread_deg);
  }

  Camera& c = result.camera;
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
  c.Check("calibrated camera");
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
  storage << "per_view_errors" << "[";
  for (const auto& v : result.views) {
    storage << "{" << "image" << v.file_name << "used" << int(v.used) << "rms_px" << v.rms_px;
    if (!v.reason.empty()) storage << "reason" << v.reason;
    storage << "}";
  }
  storage << "]";
  WriteBytesAtomically(path, storage.releaseAndGetString());
}

}  // namespace panicle3d::calibration
