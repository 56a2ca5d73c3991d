// The torch-free steps of training: the image split, each epoch's random stream and tile
// order, the batches, the loss targets and median-frequency class weights, against
// values worked out by hand.
#include <algorithm>
#include <numeric>

#include <gtest/gtest.h>

#include "panicle3d/core/error.h"
#include "panicle3d/segmentation2d/architecture.h"
#include "panicle3d/segmentation2d/train_steps.h"

namespace panicle3d::segmentation2d {
namespace {

// A tile whose label has `panicle` panicle pixels (the first ones in raster order) and,
// when `counted` >= 0, a loss mask over its first `counted` pixels.
LabelledTile Tile(int panicle, int counted = -1, int source_image = 0) {
  LabelledTile tile;
  tile.image = cv::Mat(kTileHeight, kTileWidth, CV_8UC3, cv::Scalar(10, 20, 30));
  tile.label = cv::Mat::zeros(kTileHeight, kTileWidth, CV_8UC1);
  for (int p = 0; p < panicle; ++p) tile.label.at<std::uint8_t>(p / kTileWidth, p % kTileWidth) = 1;
  if (counted >= 0) {
    tile.loss_mask = cv::Mat::zeros(kTileHeight, kTileWidth, CV_8UC1);
    for (int p = 0; p < counted; ++p) tile.loss_mask.at<std::uint8_t>(p / kTileWidth, p % kTileWidth) = 255;
  }
  tile.source_image = source_image;
  return tile;
}

TEST(Segmentation2dTrainSteps, SplitHoldsOutWholeImagesAndKeepsOneForTraining) {
  const ImageSplit split = SplitImages(10, 0.25, 7);
  EXPECT_EQ(split.validation.size(), 3u);  // ceil(2.5)
  EXPECT_EQ(split.train.size(), 7u);
  std::vector<int> all = split.validation;
  all.insert(all.end(), split.train.begin(), split.train.end());
  std::sort(all.begin(), all.end());
  std::vector<int> expected(10);
  std::iota(expected.begin(), expected.end(), 0);
  EXPECT_EQ(all, expected);
  // A function of the seed.
  const ImageSplit again = SplitImages(10, 0.25, 7), other = SplitImages(10, 0.25, 8);
  EXPECT_EQ(again.validation, split.validation);
  EXPECT_EQ(again.train, split.train);
  EXPECT_TRUE(other.validation != split.validation || other.train != split.train);
  // A single image is never held out, and one image is always trained on.
  EXPECT_TRUE(SplitImages(1, 0.5, 1).validation.empty());
  EXPECT_EQ(SplitImages(2, 0.9, 1).validation.size(), 1u);
  EXPECT_EQ(SplitImages(2, 0.9, 1).train.size(), 1u);
  EXPECT_TRUE(SplitImages(5, 0.0, 1).validation.empty());
}

TEST(Segmentation2dTrainSteps, EpochStreamsDependOnSeedAndEpochOnly) {
  std::mt19937_64 a = EpochRandom(5, 3), b = EpochRandom(5, 3), c = EpochRandom(5, 4);
  std::mt19937_64 d = EpochRandom(5 + (std::uint64_t(1) << 32), 3);  // the seed's high half counts
  const auto first = a();
  EXPECT_EQ(first, b());
  EXPECT_NE(first, c());
  EXPECT_NE(first, d());
  // The order is a permutation drawn from the stream, so it repeats with it.
  std::mt19937_64 r1 = EpochRandom(9, 1), r2 = EpochRandom(9, 1);
  const std::vector<std::size_t> order = EpochOrder(50, r1);
  EXPECT_EQ(order, EpochOrder(50, r2));
  EXPECT_EQ(r1(), r2());  // and leaves both streams in one state
  std::vector<std::size_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) EXPECT_EQ(sorted[i], i);
  EXPECT_FALSE(std::is_sorted(order.begin(), order.end()));
}

TEST(Segmentation2dTrainSteps, BatchesFollowTheOrderAndTheLastOneIsShort) {
  std::vector<LabelledTile> stored;
  for (int t = 0; t < 5; ++t) stored.push_back(Tile(t + 1));
  std::vector<const LabelledTile*> tiles;
  for (const auto& t : stored) tiles.push_back(&t);
  const std::vector<std::size_t> order{3, 0, 2, 1, 4};
  std::mt19937_64 random(1);
  const TileBatch first = TrainingBatch(tiles, order, 0, 2, false, random);
  ASSERT_EQ(first.images.size(), 2u);
  EXPECT_EQ(first.labels[0].data, stored[3].label.data);  // shared, not copied
  EXPECT_EQ(first.labels[1].data, stored[0].label.data);
  EXPECT_EQ(first.images[1].data, stored[0].image.data);
  const TileBatch last = TrainingBatch(tiles, order, 2, 2, false, random);
  ASSERT_EQ(last.images.size(), 1u);
  EXPECT_EQ(last.labels[0].data, stored[4].label.data);
  EXPECT_TRUE(last.loss_masks[0].empty());
  // Augmented: AugmentTile of each tile in order, from the same stream.
  std::mt19937_64 r1(4), r2(4);
  const TileBatch augmented = TrainingBatch(tiles, order, 1, 2, true, r1);
  ASSERT_EQ(augmented.images.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const LabelledTile expected = AugmentTile(*tiles[order[2 + i]], r2);
    EXPECT_EQ(cv::norm(augmented.images[i], expected.image, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(augmented.labels[i], expected.label, cv::NORM_INF), 0.0);
  }
  EXPECT_EQ(r1(), r2());
}

TEST(Segmentation2dTrainSteps, LossTargetsIgnorePixelsOutsideTheLossMask) {
  const int pixels = kTileWidth * kTileHeight;
  const LabelledTile all = Tile(5), masked = Tile(7, 3);  // masked: panicle 0..6, counted 0..2
  std::vector<std::int64_t> targets(2 * std::size_t(pixels), 42);
  WriteLossTargets({all.label, masked.label}, {all.loss_mask, masked.loss_mask}, targets.data());
  for (int p = 0; p < pixels; ++p) {
    ASSERT_EQ(targets[p], p < 5 ? 1 : 0) << p;
    ASSERT_EQ(targets[pixels + p], p < 3 ? 1 : kIgnoredLabel) << p;
  }
  // Any non-zero label value is panicle.
  LabelledTile bright = Tile(0);
  bright.label.at<std::uint8_t>(0, 1) = 255;
  WriteLossTargets({bright.label}, {bright.loss_mask}, targets.data());
  EXPECT_EQ(targets[0], 0);
  EXPECT_EQ(targets[1], 1);
}

TEST(Segmentation2dTrainSteps, MedianFrequencyWeightsOfTwoClasses) {
  // Tile a: 100 counted pixels, 20 of them panicle; tile b: 100 counted, none panicle.
  // freq(background) = 180 / 200 = 0.9, freq(panicle) = 20 / 100 = 0.2 (only tile a has
  // panicle), median 0.55.
  const LabelledTile a = Tile(20, 100), b = Tile(0, 100);
  const std::array<double, 2> weights = MedianFrequencyWeights({&a, &b});
  EXPECT_DOUBLE_EQ(weights[0], 0.55 / 0.9);
  EXPECT_DOUBLE_EQ(weights[1], 0.55 / 0.2);
  // Pixels outside the loss mask are not counted: the same tiles with labels beyond it.
  const LabelledTile a2 = Tile(150, 100), b2 = Tile(0, 100);
  LabelledTile a3 = a2;
  a3.label = a2.label.clone();
  for (int p = 20; p < 100; ++p) a3.label.at<std::uint8_t>(p / kTileWidth, p % kTileWidth) = 0;
  const std::array<double, 2> same = MedianFrequencyWeights({&a3, &b2});
  EXPECT_DOUBLE_EQ(same[0], weights[0]);
  EXPECT_DOUBLE_EQ(same[1], weights[1]);
  EXPECT_THROW(MedianFrequencyWeights({&b, &b2}), InputError);
}

}  // namespace
}  // namespace panicle3d::segmentation2d
