#pragma once
// Training data for SegNet: every image paired with its panicle label mask (same stem,
// the mask format of docs/formats.md#masks), padded and cut into tiles like the paper.
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "panicle3d/core/progress.h"

namespace panicle3d::segmentation2d {

struct LabelledTile {
  cv::Mat image;  // CV_8UC3 BGR, kTileWidth x kTileHeight
  cv::Mat label;  // CV_8UC1, 0 = not panicle, 1 = panicle
  // CV_8UC1, nonzero where the loss counts (the plant's silhouette); empty = everywhere.
  // Inference ANDs its output with the silhouette, so off-plant pixels teach nothing but
  // would dominate the loss (black booth background is most of every tile).
  cv::Mat loss_mask;
  int source_image = 0;  // index into TrainingSet::image_names
};

struct TrainingSet {
  std::vector<std::string> image_names;  // file names, sorted
  std::vector<LabelledTile> tiles;
  cv::Size image_size;  // size of the (first) image: the training scale
  std::uint64_t panicle_pixels = 0, pixels = 0;
};

struct TrainingSetOptions {
  std::filesystem::path images_dir;  // JPEG/PNG/TIFF images
  std::filesystem::path labels_dir;  // <stem>.png per image: 0 = not panicle, 255 or 1 = panicle
  // <stem>.png plant silhouettes (docs/formats.md#masks); empty = the loss covers every pixel
  // (paper). With silhouettes, tiles without a plant pixel are dropped and "background
  // tiles" are the plant tiles without panicle.
  std::filesystem::path silhouettes_dir;
  // Fraction of tiles without any panicle pixel that are kept (deterministic, by seed);
  // 1 = every tile (paper). Fewer background-only tiles make an epoch cheaper on CPU.
  double background_tile_fraction = 1.0;
  // 0 (default): images are used as they are and must share one size. W > 0: every
  // image is decoded at the reduction r in {1, 2, 4, 8} that makes it W wide, exactly as
  // `segment` decodes views (JPEG DCT scaling), so one set can mix views rendered or shot
  // at different resolutions and the net learns the pixels it will see at inference.
  // Labels are reduced by majority (a reduced pixel is panicle if at least half of its
  // full pixels are), silhouettes by "any pixel" as in `segment`.
  int image_width = 0;
  std::uint64_t seed = 1;

  void Check() const;
};

// Throws InputError naming the file for an image without a label (or silhouette), a
// label or silhouette of another size or with values other than 0/1/255, mixed image sizes, or an empty folder.
TrainingSet LoadTrainingSet(const TrainingSetOptions& options, const ProgressCallback& progress = {});

// Pixels the loss counts in `tile` (all, or those in its loss mask) and the panicle pixels among them.
struct LossPixelCounts {
  std::int64_t counted = 0, panicle = 0;
};
LossPixelCounts CountLossPixels(const LabelledTile& tile);

// A random horizontal flip (p = 0.5, of image, label and loss mask together) and
// brightness / white-balance jitter of the image. Returns new pixel buffers: `tile`, which
// the training set keeps for every epoch, is never modified.
LabelledTile AugmentTile(const LabelledTile& tile, std::mt19937_64& random);

// Tiles of the images whose index is in `image_indices`.
std::vector<const LabelledTile*> TilesOfImages(const TrainingSet& set, const std::vector<int>& image_indices);

}  // namespace panicle3d::segmentation2d
