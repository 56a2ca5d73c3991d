// Training-data augmentation: flips move image, label and loss mask together, and the
// stored tile (reused every epoch) is never changed.
#include <random>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "panicle3d/segmentation2d/architecture.h"
#include "panicle3d/segmentation2d/training_data.h"

namespace panicle3d::segmentation2d {
namespace {

bool Equal(const cv::Mat& a, const cv::Mat& b) { return a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0; }

TEST(Segmentation2dTrainingData, AugmentationFlipsImageLabelAndMaskTogetherAndKeepsTheTile) {
  // Panicle = the left 100 columns, drawn bright in the image; the loss mask is the top half.
  LabelledTile tile;
  tile.image = cv::Mat(kTileHeight, kTileWidth, CV_8UC3, cv::Scalar(20, 20, 20));
  tile.label = cv::Mat::zeros(kTileHeight, kTileWidth, CV_8UC1);
  tile.loss_mask = cv::Mat::zeros(kTileHeight, kTileWidth, CV_8UC1);
  tile.image(cv::Rect(0, 0, 100, kTileHeight)).setTo(cv::Scalar(200, 200, 200));
  tile.label(cv::Rect(0, 0, 100, kTileHeight)).setTo(1);
  tile.loss_mask(cv::Rect(0, 0, 200, kTileHeight / 2)).setTo(255);
  const LabelledTile original{tile.image.clone(), tile.label.clone(), tile.loss_mask.clone(), 0};
  cv::Mat flipped_label, flipped_mask;
  cv::flip(original.label, flipped_label, 1);
  cv::flip(original.loss_mask, flipped_mask, 1);

  std::mt19937_64 random(9);
  int flips = 0;
  const int draws = 40;
  for (int draw = 0; draw < draws; ++draw) {
    const LabelledTile out = AugmentTile(tile, random);
    // The label must still mark the bright pixels of the augmented image.
    cv::Mat bright;
    cv::extractChannel(out.image, bright, 0);
    cv::compare(bright, 110, bright, cv::CMP_GT);
    cv::Mat label_255 = out.label * 255;
    ASSERT_TRUE(Equal(bright, label_255)) << "draw " << draw;
    const bool flipped = Equal(out.label, flipped_label);
    flips += flipped;
    EXPECT_TRUE(Equal(out.loss_mask, flipped ? flipped_mask : original.loss_mask)) << "draw " << draw;
    ASSERT_TRUE(Equal(tile.image, original.image) && Equal(tile.label, original.label) &&
                Equal(tile.loss_mask, original.loss_mask))
        << "draw " << draw << " changed the stored tile";
  }
  EXPECT_GT(flips, 5);
  EXPECT_LT(flips, draws - 5);
}

}  // namespace
}  // namespace panicle3d::segmentation2d
