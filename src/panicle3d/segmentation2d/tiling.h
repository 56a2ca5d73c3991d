#pragma once
// The paper's patching: pad an image with black at the right and bottom to the next
// multiple of the tile size, cut it into kTileWidth x kTileHeight tiles (row-major),
// and splice per-tile results back, trimmed to the image size.
#include <vector>

#include <opencv2/core.hpp>

#include "panicle3d/segmentation2d/architecture.h"

namespace panicle3d::segmentation2d {

struct TileLayout {
  cv::Size image_size;
  cv::Size padded_size;  // next multiple of kTileWidth x kTileHeight
  int columns = 0, rows = 0;

  int count() const { return columns * rows; }
  // Tile `index` (row-major) in padded-image pixels.
  cv::Rect TileRect(int index) const;
};

// Throws InputError for an empty size.
TileLayout MakeTileLayout(cv::Size image_size);

// `image` (any type) copied into a black (zero) canvas of layout.padded_size.
cv::Mat PadToLayout(const cv::Mat& image, const TileLayout& layout);

// Tile `index` of an already padded image, as a deep copy.
cv::Mat CutTile(const cv::Mat& padded, const TileLayout& layout, int index);

// Splices `tiles` (layout.count() of them, all of one type and kTileWidth x kTileHeight;
// an empty Mat leaves its tile zero) and trims to layout.image_size.
cv::Mat SpliceTiles(const std::vector<cv::Mat>& tiles, const TileLayout& layout, int type);

}  // namespace panicle3d::segmentation2d
