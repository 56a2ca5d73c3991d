#pragma once
// The torch-free steps of Train (train.h): the image split, each epoch's random stream
// and tile order, the training batches, the loss targets and the class weights.
// Internal to segmentation2d/ and its tests.
#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "panicle3d/segmentation2d/training_data.h"

namespace panicle3d::segmentation2d {

// The images held out for validation and those trained on, split by image so that
// validation tiles are not neighbours of training tiles: a shuffle by `seed`, the first
// ceil(fraction x count) held out, but none of a single image and never all of them.
struct ImageSplit {
  std::vector<int> validation, train;
};
ImageSplit SplitImages(int image_count, double validation_fraction, std::uint64_t seed);

// Random stream for one epoch: a function of (seed, epoch) only, so resuming at epoch k
// reproduces the uninterrupted run.
std::mt19937_64 EpochRandom(std::uint64_t seed, int epoch);

// The order in which an epoch visits `tiles` tiles: a shuffle drawn from `random`.
std::vector<std::size_t> EpochOrder(std::size_t tiles, std::mt19937_64& random);

// The tiles of SGD step `batch` (batch_size of them in `order`, fewer at the end),
// augmented with `random` when asked.
struct TileBatch {
  std::vector<cv::Mat> images, labels, loss_masks;
};
TileBatch TrainingBatch(const std::vector<const LabelledTile*>& tiles, const std::vector<std::size_t>& order,
                        std::size_t batch, std::size_t batch_size, bool augment, std::mt19937_64& random);

// Pixels outside a tile's loss mask get kIgnoredLabel, which cross_entropy skips (its
// default ignore_index).
constexpr std::int64_t kIgnoredLabel = -100;

// The class of every pixel of the tiles, tile by tile in raster order, into `out`
// (kTileHeight x kTileWidth per tile): 1 panicle, 0 not, kIgnoredLabel outside the loss
// mask (an empty mask counts every pixel).
void WriteLossTargets(const std::vector<cv::Mat>& labels, const std::vector<cv::Mat>& loss_masks, std::int64_t* out);

// SegNet's median-frequency balancing: freq(c) = pixels of c / pixels of the tiles that
// contain c; weight(c) = median(freq) / freq(c). Only pixels the loss counts are counted.
// Throws InputError when no tile has a panicle pixel.
std::array<double, 2> MedianFrequencyWeights(const std::vector<const LabelledTile*>& tiles);

}  // namespace panicle3d::segmentation2d
