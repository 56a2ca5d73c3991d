#include "panicle3d/carving/carving_view.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"

namespace panicle3d::carving {

CarvingView::CarvingView(std::string name, const Camera& camera, const Eigen::Isometry3d& camera_from_plant,
                         const cv::Mat& mask, int block_px)
    : name_(std::move(name)),
      camera_(camera),
      rotation_(camera_from_plant.linear()),
      translation_(camera_from_plant.translation()) {
  if (mask.type() != CV_8UC1 || mask.cols != camera.width || mask.rows != camera.height) {
    ThrowInputError("{}: the silhouette is {}x{} but the camera expects {}x{}; check the rig and the images", name_,
                    mask.cols, mask.rows, camera.width, camera.height);
  }
  if (block_px < 1 || block_px > 1024 || (block_px & (block_px - 1)) != 0) {
    ThrowInternalError("CarvingView: block_px must be a power of two in 1..1024");
  }
  block_shift_ = __builtin_ctz(unsigned(block_px));
  cv::Mat binary = mask != 0;
  box_ = cv::boundingRect(binary);
  binary(box_).copyTo(mask_);
  mask_ /= 255;
  foreground_ = std::uint64_t(cv::countNonZero(mask_));
  if (box_.empty()) return;
  tiles_per_row_ = (mask_.cols + 7) / 8;
  tiles_.assign(std::size_t(tiles_per_row_) * std::size_t((mask_.rows + 7) / 8), 0);
  for (int y = 0; y < mask_.rows; ++y) {
    const std::uint8_t* row = mask_.ptr<std::uint8_t>(y);
    std::uint64_t* tile_row = tiles_.data() + std::size_t(y >> 3) * std::size_t(tiles_per_row_);
    for (int x = 0; x < mask_.cols; ++x) {
      if (row[x]) tile_row[x >> 3] |= std::uint64_t(1) << (((y & 7) << 3) | (x & 7));
    }
  }
  block_x0_ = box_.x >> block_shift_;
  block_y0_ = box_.y >> block_shift_;
  const int bx1 = (box_.x + box_.width - 1) >> block_shift_, by1 = (box_.y + box_.height - 1) >> block_shift_;
  cv::Mat counts = cv::Mat::zeros(by1 - block_y0_ + 1, bx1 - block_x0_ + 1, CV_32S);
  for (int y = 0; y < mask_.rows; ++y) {
    const std::uint8_t* row = mask_.ptr<std::uint8_t>(y);
    int* out = counts.ptr<int>(((y + box_.y) >> block_shift_) - block_y0_);
    for (int x = 0; x < mask_.cols; ++x) out[((x + box_.x) >> block_shift_) - block_x0_] += row[x];
  }
  integral_ = cv::Mat::zeros(counts.rows + 1, counts.cols + 1, CV_32S);
  for (int y = 0; y < counts.rows; ++y) {
    int running = 0;
    for (int x = 0; x < counts.cols; ++x) {
      running += counts.at<int>(y, x);
      integral_.at<int>(y + 1, x + 1) = integral_.at<int>(y, x + 1) + running;
    }
  }
}

}  // namespace panicle3d::carving
