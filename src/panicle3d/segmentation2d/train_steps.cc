#include "panicle3d/segmentation2d/train_steps.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"
#include "panicle3d/segmentation2d/architecture.h"

namespace panicle3d::segmentation2d {

ImageSplit SplitImages(int image_count, double validation_fraction, std::uint64_t seed) {
  std::vector<int> order(image_count);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 split_random(seed);
  std::shuffle(order.begin(), order.end(), split_random);
  int validation_count = static_cast<int>(std::ceil(validation_fraction * image_count));
  if (image_count < 2) validation_count = 0;
  validation_count = std::min(validation_count, image_count - 1);
  ImageSplit split;
  split.validation.assign(order.begin(), order.begin() + validation_count);
  split.train.assign(order.begin() + validation_count, order.end());
  return split;
}

std::mt19937_64 EpochRandom(std::uint64_t seed, int epoch) {
  std::seed_seq sequence{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                         static_cast<std::uint32_t>(epoch), 0x5e9e7u};
  return std::mt19937_64(sequence);
}

std::vector<std::size_t> EpochOrder(std::size_t tiles, std::mt19937_64& random) {
  std::vector<std::size_t> permutation(tiles);
  std::iota(permutation.begin(), permutation.end(), 0);
  std::shuffle(permutation.begin(), permutation.end(), random);
  return permutation;
}

TileBatch TrainingBatch(const std::vector<const LabelledTile*>& tiles, const std::vector<std::size_t>& order,
                        std::size_t batch, std::size_t batch_size, bool augment, std::mt19937_64& random) {
  TileBatch out;
  for (std::size_t i = batch * batch_size; i < std::min(order.size(), (batch + 1) * batch_size); ++i) {
    const LabelledTile& stored = *tiles[order[i]];
    const LabelledTile tile = augment ? AugmentTile(stored, random) : stored;
    out.images.push_back(tile.image);
    out.labels.push_back(tile.label);
    out.loss_masks.push_back(tile.loss_mask);
  }
  return out;
}

void WriteLossTargets(const std::vector<cv::Mat>& labels, const std::vector<cv::Mat>& loss_masks, std::int64_t* out) {
  for (std::size_t t = 0; t < labels.size(); ++t) {
    const cv::Mat& mask = loss_masks[t];
    for (int y = 0; y < kTileHeight; ++y) {
      const unsigned char* row = labels[t].ptr<unsigned char>(y);
      const unsigned char* counted = mask.empty() ? nullptr : mask.ptr<unsigned char>(y);
      for (int x = 0; x < kTileWidth; ++x) *out++ = counted && !counted[x] ? kIgnoredLabel : (row[x] ? 1 : 0);
    }
  }
}

std::array<double, 2> MedianFrequencyWeights(const std::vector<const LabelledTile*>& tiles) {
  std::array<double, 2> class_pixels{0, 0}, present_pixels{0, 0};
  for (const LabelledTile* tile : tiles) {
    const LossPixelCounts pixels = CountLossPixels(*tile);
    const double total = static_cast<double>(pixels.counted), panicle = static_cast<double>(pixels.panicle);
    const std::array<double, 2> count{total - panicle, panicle};
    for (int c = 0; c < 2; ++c) {
      if (count[c] > 0) {
        class_pixels[c] += count[c];
        present_pixels[c] += total;
      }
    }
  }
  if (class_pixels[1] == 0) ThrowOptionError("labels", "no panicle pixel in the training tiles; check the masks");
  const double f0 = class_pixels[0] / present_pixels[0], f1 = class_pixels[1] / present_pixels[1];
  const double median = 0.5 * (f0 + f1);  // the median of two values
  return {median / f0, median / f1};
}

}  // namespace panicle3d::segmentation2d
