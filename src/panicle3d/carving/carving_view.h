#pragma once
// One view as the carver sees it: the camera at the mask's resolution, the plant-to-camera
// pose, and the silhouette cropped to its foreground bounding box with a block-summed
// integral image for "how many silhouette pixels in this rectangle" queries. Pixels outside
// the box are background. Memory is ~1 + 1/8 byte per box pixel (byte mask for the surface
// model, bit tiles for the carver) plus 4/B^2 for the integral.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "panicle3d/core/camera.h"

namespace panicle3d::carving {

// Inclusive pixel rectangle [u0, u1] x [v0, v1].
struct PixelRect {
  int u0 = 0, v0 = 0, u1 = -1, v1 = -1;
  bool Empty() const { return u1 < u0 || v1 < v0; }
  std::uint64_t Area() const { return Empty() ? 0 : std::uint64_t(u1 - u0 + 1) * std::uint64_t(v1 - v0 + 1); }
};

class CarvingView {
 public:
  CarvingView() = default;
  // mask: CV_8UC1 of camera.width x camera.height, non-zero = silhouette. block_px, a
  // power of two, is the integral image's cell: counts are only asked for block-aligned
  // rectangles enclosing the query (block_px = 1 is exact). The default 8 gives one entry
  // per bit tile: the cell tests wait on integral-image cache misses, and this integral is
  // a quarter of the size that blocks of 4 would need.
  CarvingView(std::string name, const Camera& camera, const Eigen::Isometry3d& camera_from_plant, const cv::Mat& mask,
              int block_px = 8);

  const std::string& name() const { return name_; }
  const Camera& camera() const { return camera_; }
  const Eigen::Matrix3d& rotation() const { return rotation_; }        // camera from plant
  const Eigen::Vector3d& translation() const { return translation_; }  // mm
  const cv::Rect& box() const { return box_; }                         // foreground bounding box
  std::uint64_t foreground_pixels() const { return foreground_; }
  const cv::Mat& mask_crop() const { return mask_; }  // 0/1 over box()
  // Bit tiles of the mask over box(), as IsForeground reads them.
  const std::uint64_t* tiles() const { return tiles_.data(); }
  int tiles_per_row() const { return tiles_per_row_; }

  Eigen::Vector3d ToCamera(const Eigen::Vector3d& plant_point) const { return rotation_ * plant_point + translation_; }
  // Pixel whose square contains the projection (u = floor(x + 0.5)); false when the
  // point is not in front of the camera (z <= 0).
  bool PixelOfCameraPoint(const Eigen::Vector3d& camera_point, int* u, int* v) const {
    if (!(camera_point.z() > 0)) return false;
    const Eigen::Vector2d p = camera_.Project(camera_point);
    // Clamp before converting so far-away projections cannot overflow an int.
    *u = int(std::clamp(std::floor(p.x() + 0.5), -1e9, 1e9));
    *v = int(std::clamp(std::floor(p.y() + 0.5), -1e9, 1e9));
    return true;
  }
  bool InImage(int u, int v) const { return u >= 0 && v >= 0 && u < camera_.width && v < camera_.height; }
  bool IsForeground(int u, int v) const {
    const int x = u - box_.x, y = v - box_.y;
    if (x < 0 || y < 0 || x >= box_.width || y >= box_.height) return false;
    const std::uint64_t tile = tiles_[std::size_t(y >> 3) * std::size_t(tiles_per_row_) + std::size_t(x >> 3)];
    return (tile >> (((y & 7) << 3) | (x & 7))) & 1u;
  }
  // Silhouette pixels in the block-aligned rectangle enclosing `rect`, which must lie in
  // the image; *enclosing_area receives that rectangle's area clipped to the image. So
  // count == 0 proves `rect` is background, count == *enclosing_area proves it is all
  // silhouette; anything else decides nothing. Inline, with shifts for the power-of-two
  // block: the hierarchical carver asks this millions of times per plant.
  std::uint64_t CountInBlocks(const PixelRect& rect, std::uint64_t* enclosing_area) const {
    const int s = block_shift_, b = 1 << s;
    const int bx0 = rect.u0 >> s, bx1 = rect.u1 >> s, by0 = rect.v0 >> s, by1 = rect.v1 >> s;
    const int eu1 = std::min(bx1 * b + b - 1, camera_.width - 1), ev1 = std::min(by1 * b + b - 1, camera_.height - 1);
    *enclosing_area = std::uint64_t(eu1 - bx0 * b + 1) * std::uint64_t(ev1 - by0 * b + 1);
    const IntegralCorners c = CornersOf(rect);
    if (!c.top) return 0;
    const std::int64_t sum = std::int64_t(c.bottom[c.x1]) - c.top[c.x1] - c.bottom[c.x0] + c.top[c.x0];
    return std::uint64_t(sum);
  }
  // Asks the cache for the integral-image entries CountInBlocks(rect) will read.
  void PrefetchBlocks(const PixelRect& rect) const {
    const IntegralCorners c = CornersOf(rect);
    if (!c.top) return;
    __builtin_prefetch(c.top + c.x0);
    __builtin_prefetch(c.top + c.x1);
    __builtin_prefetch(c.bottom + c.x0);
    __builtin_prefetch(c.bottom + c.x1);
  }

 private:
  // The integral rows and columns whose four entries sum the blocks of `rect` that
  // integral_ covers; top == nullptr when none.
  struct IntegralCorners {
    const std::int32_t* top = nullptr;
    const std::int32_t* bottom = nullptr;
    int x0 = 0, x1 = 0;
  };
  IntegralCorners CornersOf(const PixelRect& rect) const {
    IntegralCorners c;
    if (integral_.empty()) return c;
    const int s = block_shift_;
    const int x0 = std::max((rect.u0 >> s) - block_x0_, 0), y0 = std::max((rect.v0 >> s) - block_y0_, 0);
    const int x1 = std::min((rect.u1 >> s) - block_x0_, integral_.cols - 2),
              y1 = std::min((rect.v1 >> s) - block_y0_, integral_.rows - 2);
    if (x1 < x0 || y1 < y0) return c;
    c.top = integral_.ptr<std::int32_t>(y0);
    c.bottom = integral_.ptr<std::int32_t>(y1 + 1);
    c.x0 = x0;
    c.x1 = x1 + 1;
    return c;
  }

  std::string name_;
  Camera camera_;
  Eigen::Matrix3d rotation_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_ = Eigen::Vector3d::Zero();
  cv::Rect box_;
  cv::Mat mask_;  // CV_8UC1 0/1 over box_
  // The same mask as 8x8-pixel tiles of one bit per pixel (bit 8 * row + column), tiles
  // row-major: a carved cell's few-pixel footprint then spans a few cache lines instead of
  // one line per image row.
  std::vector<std::uint64_t> tiles_;
  int tiles_per_row_ = 0;
  int block_shift_ = 3;              // block side = 1 << block_shift_ pixels
  cv::Mat integral_;                 // CV_32S, (blocks_y + 1) x (blocks_x + 1), blocks anchored at the image origin
  int block_x0_ = 0, block_y0_ = 0;  // first block covered by integral_
  std::uint64_t foreground_ = 0;
};

}  // namespace panicle3d::carving
