#include "panicle3d/calibration/chessboard.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"

namespace panicle3d::calibration {

std::vector<cv::Point3f> ChessboardPattern::ObjectPoints() const {
  std::vector<cv::Point3f> points;
  for (int k = 0; k < CornerCount(); ++k) {
    const Eigen::Vector3d p = ObjectPoint(k);
    points.emplace_back(float(p.x()), float(p.y()), 0.0f);
  }
  return points;
}

Eigen::Vector3d ChessboardPattern::ObjectPoint(int k) const {
  return {(k % inner_x) * square_mm, (k / inner_x) * square_mm, 0.0};
}

std::string ChessboardPattern::ToString() const { return std::to_string(inner_x) + "x" + std::to_string(inner_y); }

namespace {

// Mean grey level in a small disc around p (clamped to the image); NaN when outside.
double MeanAround(const cv::Mat& gray, cv::Point2f p, float radius) {
  const int r = std::max(1, int(radius));
  const cv::Rect box(int(std::lround(p.x)) - r, int(std::lround(p.y)) - r, 2 * r + 1, 2 * r + 1);
  const cv::Rect clipped = box & cv::Rect(0, 0, gray.cols, gray.rows);
  if (clipped.area() < box.area() / 2) return std::nan("");
  return cv::mean(gray(clipped))[0];
}

// Makes corner 0 the corner whose outward diagonal square is dark. For a pattern with
// inner_x + inner_y odd, that square and the one outside the last corner have opposite
// colours, so this fixes the half-turn ambiguity of the detector.
void CanonicalizeOrder(const cv::Mat& gray, const ChessboardPattern& pattern, std::vector<cv::Point2f>* corners) {
  if ((pattern.inner_x + pattern.inner_y) % 2 == 0) return;
  const auto& c = *corners;
  const int nx = pattern.inner_x, n = int(c.size());
  // Centre of the square diagonally outside a corner: the corner minus half the diagonal
  // step towards the board's inside.
  auto outside = [&](int corner, int inward) { return c[corner] + 0.5f * (c[corner] - c[inward]); };
  const cv::Point2f first = outside(0, nx + 1), last = outside(n - 1, n - 2 - nx);
  const float radius = 0.15f * float(cv::norm(c[0] - c[nx + 1]));
  const double first_level = MeanAround(gray, first, radius), last_level = MeanAround(gray, last, radius);
  if (std::isnan(first_level) || std::isnan(last_level)) return;
  if (first_level > last_level) std::reverse(corners->begin(), corners->end());
}

}  // namespace

DetectedBoard DetectChessboard(const cv::Mat& gray, const ChessboardPattern& pattern) {
  DetectedBoard board;
  board.image_size = gray.size();
  const cv::Size size(pattern.inner_x, pattern.inner_y);
  std::vector<cv::Point2f> corners;
  // Cascade, cheapest first. The classic detector without adaptive thresholding finds a
  // frontal board quickly and copes with small squares; its corners are refined with
  // cornerSubPix in a window scaled to the square size. Adaptive thresholding is not used:
  // on oblique boards (the turntable board seen nearly edge-on) its quad linking is very
  // slow and still fails. Those go to the slower findChessboardCornersSB, but only when the
  // cheap checkChessboard sees a board, because SB is slow on board-less images (the
  // board's back on the turntable).
  bool found = cv::findChessboardCorners(gray, size, corners, cv::CALIB_CB_FAST_CHECK | cv::CALIB_CB_NORMALIZE_IMAGE) &&
               int(corners.size()) == pattern.CornerCount();
  if (!found && cv::checkChessboard(gray, size)) {
    found = cv::findChessboardCornersSB(gray, size, corners) && int(corners.size()) == pattern.CornerCount();
  }
  if (!found) {
    board.reason = "no " + pattern.ToString() + " chessboard found";
    return board;
  }
  double step = std::numeric_limits<double>::infinity();
  for (int k = 0; k + 1 < pattern.CornerCount(); ++k) {
    if ((k + 1) % pattern.inner_x != 0) step = std::min(step, double(cv::norm(corners[k + 1] - corners[k])));
  }
  const int half = std::clamp(int(0.4 * step), 2, 15);
  cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  CanonicalizeOrder(gray, pattern, &corners);
  board.found = true;
  board.corners = std::move(corners);
  return board;
}

std::vector<DetectedBoard> DetectChessboards(const std::vector<std::filesystem::path>& images,
                                             const ChessboardPattern& pattern, const ProgressCallback& progress) {
  pattern.Check();
  std::vector<DetectedBoard> boards(images.size());
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(std::size_t(0), images.size(), [&](std::size_t i) {
    const cv::Mat bgr = ReadImage(images[i]);
    cv::Mat gray;
    cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
    boards[i] = DetectChessboard(gray, pattern);
    boards[i].file_name = images[i].filename().string();
    boards[i].path = images[i];
    ReportProgress(progress, "chessboards", ++done, images.size());
  });
  return boards;
}

void RequireSameImageSize(const std::vector<DetectedBoard>& boards) {
  for (const DetectedBoard& b : boards) {
    if (b.image_size != boards.front().image_size) {
      ThrowInputError("{} is {}x{} but {} is {}x{}: all calibration images must have the same size; remove or "
                      "re-export the odd one",
                      b.path.string(), b.image_size.width, b.image_size.height, boards.front().path.string(),
                      boards.front().image_size.width, boards.front().image_size.height);
    }
  }
}

std::string FirstFewViews(const std::vector<std::string>& views) {
  constexpr std::size_t kListed = 5;
  if (views.empty()) return "none";
  std::string list;
  for (std::size_t i = 0; i < std::min(views.size(), kListed); ++i) list += (i ? ", " : "") + views[i];
  if (views.size() > kListed) list += " and " + std::to_string(views.size() - kListed) + " more";
  return list;
}

}  // namespace panicle3d::calibration
