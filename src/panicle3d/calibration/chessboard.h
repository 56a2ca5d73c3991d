#pragma once
// Chessboard detection shared by every calibrate command: the pattern, sub-pixel corners
// per image, and a corner order that is the same in every image (so board poses of a
// turntable sequence are comparable).
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "panicle3d/core/progress.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::calibration {

struct ChessboardPattern {
  int inner_x = 14;         // inner corners along a row (paper: 15x10 squares -> 14x9)
  int inner_y = 9;          // inner corners along a column
  double square_mm = 30.0;  // printed square edge (simulator: 30 mm)

  // `pattern` ("14x9", the inner corners) and `square_mm`.
  void Declare(OptionSet& set);
  // Throws OptionError unless both counts are 2..100 and the square size is positive.
  void Check() const;
  int CornerCount() const { return inner_x * inner_y; }
  // Corner k = x + inner_x * y at (x * square, y * square, 0) mm in the board frame.
  std::vector<cv::Point3f> ObjectPoints() const;
  Eigen::Vector3d ObjectPoint(int k) const;
  std::string ToString() const;  // "14x9"
};

struct DetectedBoard {
  std::string file_name;
  std::filesystem::path path;
  cv::Size image_size;
  bool found = false;
  std::string reason;                // why not found (empty when found)
  std::vector<cv::Point2f> corners;  // pattern order, canonical orientation
};

// Finds the inner corners (findChessboardCorners + cornerSubPix). When
// the pattern is not symmetric under a half turn (inner_x + inner_y odd) the corner order
// is made canonical: corner 0 is the one whose outer diagonal square is dark.
DetectedBoard DetectChessboard(const cv::Mat& gray, const ChessboardPattern& pattern);

// Reads and detects every image in parallel (TBB); result order = input order. Unreadable
// images throw InputError (a broken file is a user error, not a "board not found").
std::vector<DetectedBoard> DetectChessboards(const std::vector<std::filesystem::path>& images,
                                             const ChessboardPattern& pattern, const ProgressCallback& progress);

// Throws InputError naming both files unless every image has the size of the first.
void RequireSameImageSize(const std::vector<DetectedBoard>& boards);

// "a, b, c, d, e and N more" (or "none"): views without a usable board in an error message,
// one readable line even when 90 views failed.
std::string FirstFewViews(const std::vector<std::string>& views);

}  // namespace panicle3d::calibration
