// Training-data augmentation: flips move image, label and loss mask together, and the
// stored tile (reused every epoch) is never changed.
#include <random>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/segmentation2d/architecture.h"
#include "panicle3d/segmentation2d/training_data.h"
#include "test_support.h"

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

// One tile-sized view and one of twice the size, decoded at 1/2 like `segment` would.
class Segmentation2dTrainingSetWidth : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* sub : {"images", "labels", "silhouettes"}) std::filesystem::create_directories(dir_ / sub);
    cv::Mat small(kTileHeight, kTileWidth, CV_8UC3, cv::Scalar(30, 120, 60));
    cv::Mat small_label = cv::Mat::zeros(small.size(), CV_8UC1);
    small_label(cv::Rect(100, 100, 50, 50)).setTo(255);
    WriteImage(dir_ / "images" / "a.png", small);
    WriteMask(dir_ / "labels" / "a.png", small_label);
    WriteMask(dir_ / "silhouettes" / "a.png", cv::Mat(small.size(), CV_8UC1, cv::Scalar(255)));

    const cv::Size big(2 * kTileWidth, 2 * kTileHeight);
    cv::Mat image(big, CV_8UC3, cv::Scalar(40, 90, 70));
    cv::circle(image, {300, 400}, 120, cv::Scalar(60, 200, 220), -1);
    WriteImage(dir_ / "images" / "b.jpg", image);
    // 2x2 blocks of the top row: 2 of 4 panicle pixels (majority: panicle), 1 of 4 (not), 4 of 4.
    cv::Mat label = cv::Mat::zeros(big, CV_8UC1);
    label.at<unsigned char>(0, 0) = label.at<unsigned char>(1, 1) = 255;
    label.at<unsigned char>(0, 2) = 255;
    label(cv::Rect(4, 0, 2, 2)).setTo(255);
    WriteMask(dir_ / "labels" / "b.png", label);
    // Off the plant except one pixel of block 5 (any pixel: plant) and all of block 7.
    cv::Mat silhouette = cv::Mat::zeros(big, CV_8UC1);
    silhouette.at<unsigned char>(1, 11) = 255;
    silhouette(cv::Rect(14, 0, 2, 2)).setTo(255);
    silhouette(cv::Rect(0, 200, big.width, 400)).setTo(255);
    WriteMask(dir_ / "silhouettes" / "b.png", silhouette);
  }
  TrainingSetOptions Options(int image_width) const {
    TrainingSetOptions options;
    options.images_dir = dir_ / "images";
    options.labels_dir = dir_ / "labels";
    options.silhouettes_dir = dir_ / "silhouettes";
    options.image_width = image_width;
    return options;
  }
  testing::ScratchDir dir_;
};

TEST_F(Segmentation2dTrainingSetWidth, DecodesEveryViewAtTheWidthLikeSegment) {
  const TrainingSet set = LoadTrainingSet(Options(kTileWidth));
  EXPECT_EQ(set.image_size, cv::Size(kTileWidth, kTileHeight));
  ASSERT_EQ(set.image_names.size(), 2u);
  const LabelledTile* b = nullptr;
  for (const LabelledTile& tile : set.tiles) {
    if (tile.source_image == 1) b = &tile;
  }
  ASSERT_NE(b, nullptr);
  // A tile-sized view is its own tile.
  EXPECT_TRUE(Equal(b->image, ReadImage(dir_ / "images" / "b.jpg", 2))) << "the tile is not the 1/2 JPEG decode";
  EXPECT_EQ(b->label.at<unsigned char>(0, 0), 1) << "2 of 4 is a majority";
  EXPECT_EQ(b->label.at<unsigned char>(0, 1), 0) << "1 of 4 is not";
  EXPECT_EQ(b->label.at<unsigned char>(0, 2), 1);
  EXPECT_NE(b->loss_mask.at<unsigned char>(0, 5), 0) << "one plant pixel makes a plant pixel";
  EXPECT_EQ(b->loss_mask.at<unsigned char>(0, 6), 0);
  EXPECT_NE(b->loss_mask.at<unsigned char>(0, 7), 0);
}

TEST_F(Segmentation2dTrainingSetWidth, MixedSizesNeedTheWidthAndAWidthTheViewsReach) {
  try {
    LoadTrainingSet(Options(0));
    FAIL() << "mixed sizes were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("`image_width`"), std::string::npos) << e.what();
  }
  try {
    LoadTrainingSet(Options(500));
    FAIL() << "a width no reduction reaches was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a.png: a 360x480 view cannot be decoded 500 px wide"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace panicle3d::segmentation2d
