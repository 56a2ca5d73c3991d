#include "panicle3d/segmentation2d/tiling.h"

#include "panicle3d/core/error.h"

namespace panicle3d::segmentation2d {

cv::Rect TileLayout::TileRect(int index) const {
  if (index < 0 || index >= count()) ThrowInternalError("tile index {} outside 0..{}", index, count() - 1);
  return {(index % columns) * kTileWidth, (index / columns) * kTileHeight, kTileWidth, kTileHeight};
}

TileLayout MakeTileLayout(cv::Size image_size) {
  if (image_size.width <= 0 || image_size.height <= 0) {
    ThrowInputError("image of {}x{} pixels cannot be tiled; give a non-empty image", image_size.width,
                    image_size.height);
  }
  TileLayout layout;
  layout.image_size = image_size;
  layout.columns = (image_size.width + kTileWidth - 1) / kTileWidth;
  layout.rows = (image_size.height + kTileHeight - 1) / kTileHeight;
  layout.padded_size = {layout.columns * kTileWidth, layout.rows * kTileHeight};
  return layout;
}

cv::Mat PadToLayout(const cv::Mat& image, const TileLayout& layout) {
  if (image.size() != layout.image_size) {
    ThrowInternalError("image {}x{} does not match its tile layout {}x{}", image.cols, image.rows,
                       layout.image_size.width, layout.image_size.height);
  }
  cv::Mat padded(layout.padded_size, image.type(), cv::Scalar::all(0));
  image.copyTo(padded(cv::Rect(0, 0, image.cols, image.rows)));
  return padded;
}

cv::Mat CutTile(const cv::Mat& padded, const TileLayout& layout, int index) {
  if (padded.size() != layout.padded_size) ThrowInternalError("CutTile needs the padded image");
  return padded(layout.TileRect(index)).clone();
}

cv::Mat SpliceTiles(const std::vector<cv::Mat>& tiles, const TileLayout& layout, int type) {
  if (static_cast<int>(tiles.size()) != layout.count()) {
    ThrowInternalError("{} tiles given for a layout of {}", tiles.size(), layout.count());
  }
  cv::Mat padded(layout.padded_size, type, cv::Scalar::all(0));
  for (int i = 0; i < layout.count(); ++i) {
    if (tiles[i].empty()) continue;
    if (tiles[i].type() != type || tiles[i].size() != cv::Size(kTileWidth, kTileHeight)) {
      ThrowInternalError("tile {} has the wrong size or type", i);
    }
    tiles[i].copyTo(padded(layout.TileRect(i)));
  }
  return padded(cv::Rect(0, 0, layout.image_size.width, layout.image_size.height)).clone();
}

}  // namespace panicle3d::segmentation2d
