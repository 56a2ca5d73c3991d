// The steps of Segment around the net: which tiles it sees and how its probabilities
// become the mask written.
#include <gtest/gtest.h>

#include "panicle3d/segmentation2d/architecture.h"
#include "panicle3d/segmentation2d/segment_steps.h"

namespace panicle3d::segmentation2d {
namespace {

TEST(Segmentation2dSegmentSteps, OnlyTilesWithASilhouettePixelAreInferred) {
  const TileLayout layout = MakeTileLayout({2 * kTileWidth - 10, 2 * kTileHeight - 20});  // 2 x 2 tiles
  ASSERT_EQ(layout.count(), 4);
  cv::Mat silhouette = cv::Mat::zeros(layout.padded_size, CV_8UC1);
  EXPECT_TRUE(TilesToInfer(layout, silhouette).empty());
  silhouette.at<std::uint8_t>(0, 0) = 255;                       // tile 0's corner
  silhouette.at<std::uint8_t>(kTileHeight + 5, kTileWidth) = 1;  // tile 3's first column
  EXPECT_EQ(TilesToInfer(layout, silhouette), (std::vector<int>{0, 3}));
  EXPECT_EQ(TilesToInfer(layout, cv::Mat()), (std::vector<int>{0, 1, 2, 3}));  // no silhouette: all
}

TEST(Segmentation2dSegmentSteps, StoredProbabilitiesAreCutAtTheThreshold) {
  EXPECT_EQ(ProbabilityCut(0.5), 127.0);  // 127/255 < 0.5 < 128/255
  EXPECT_EQ(ProbabilityCut(0.9), 229.0);
  EXPECT_EQ(ProbabilityCut(0.1), 25.0);
}

// A 2 x 2 CV_8UC1 image, row by row.
cv::Mat Pixels(std::uint8_t a, std::uint8_t b, std::uint8_t c, std::uint8_t d) {
  cv::Mat m(2, 2, CV_8UC1);
  m.at<std::uint8_t>(0, 0) = a;
  m.at<std::uint8_t>(0, 1) = b;
  m.at<std::uint8_t>(1, 0) = c;
  m.at<std::uint8_t>(1, 1) = d;
  return m;
}

bool Same(const cv::Mat& a, const cv::Mat& b) { return a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0; }

TEST(Segmentation2dSegmentSteps, MaskIsAboveTheCutInsideTheSilhouette) {
  const cv::Mat probability = Pixels(127, 128, 200, 0);
  EXPECT_TRUE(Same(PanicleMask(probability, {2, 2}, 127, cv::Mat()), Pixels(0, 255, 255, 0)));
  EXPECT_TRUE(Same(PanicleMask(probability, {2, 2}, 127, Pixels(255, 255, 0, 255)), Pixels(0, 255, 0, 0)));
  // Decoded at a reduction: scaled up to the full size first.
  const cv::Mat full = PanicleMask(cv::Mat(1, 2, CV_8UC1, cv::Scalar(200)), {8, 4}, 127, cv::Mat());
  ASSERT_EQ(full.size(), cv::Size(8, 4));
  EXPECT_EQ(cv::countNonZero(full), 32);
  EXPECT_EQ(full.at<std::uint8_t>(3, 7), 255);
}

}  // namespace
}  // namespace panicle3d::segmentation2d
