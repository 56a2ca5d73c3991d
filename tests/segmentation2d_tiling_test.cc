// Tiling is exact: the paper's patch counts, and cut + splice + trim returns the image.
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/segmentation2d/architecture.h"
#include "panicle3d/segmentation2d/tiling.h"

namespace panicle3d::segmentation2d {
namespace {

TEST(Segmentation2dTiling, PaperPatchCounts) {
  struct Case {
    cv::Size image, padded;
    int count;
  };
  // Paper section 2.3: 1971x1815 -> 2160x1920 -> 24; 4500x4000 -> 4680x4320 -> 117;
  // 6000x4000 -> 6120x4320 -> 153.
  for (const Case& c : {Case{{1971, 1815}, {2160, 1920}, 24}, Case{{4500, 4000}, {4680, 4320}, 117},
                        Case{{6000, 4000}, {6120, 4320}, 153}}) {
    const TileLayout layout = MakeTileLayout(c.image);
    EXPECT_EQ(layout.padded_size, c.padded) << c.image;
    EXPECT_EQ(layout.count(), c.count) << c.image;
  }
  // An exact multiple needs no padding.
  EXPECT_EQ(MakeTileLayout({720, 480}).padded_size, cv::Size(720, 480));
  EXPECT_EQ(MakeTileLayout({720, 480}).count(), 2);
  EXPECT_THROW(MakeTileLayout({0, 10}), InputError);
}

TEST(Segmentation2dTiling, IdentityRoundTripIsExactAndPadsBlack) {
  cv::Mat image(1001, 777, CV_8UC3);
  cv::randu(image, cv::Scalar::all(1), cv::Scalar::all(256));  // no zero pixel inside the image
  const TileLayout layout = MakeTileLayout(image.size());
  ASSERT_EQ(layout.columns, 3);
  ASSERT_EQ(layout.rows, 3);
  const cv::Mat padded = PadToLayout(image, layout);
  std::vector<cv::Mat> tiles;
  for (int i = 0; i < layout.count(); ++i) {
    tiles.push_back(CutTile(padded, layout, i));
    EXPECT_EQ(tiles.back().size(), cv::Size(kTileWidth, kTileHeight));
  }
  // The padding (right and bottom) is black: the last tile's bottom-right corner.
  EXPECT_EQ(tiles.back().at<cv::Vec3b>(kTileHeight - 1, kTileWidth - 1), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(cv::countNonZero(padded.reshape(1) == 0), (padded.total() - image.total()) * 3);
  // Tile 1 is the second column of the first row.
  EXPECT_EQ(tiles[1].at<cv::Vec3b>(0, 0), image.at<cv::Vec3b>(0, kTileWidth));
  const cv::Mat spliced = SpliceTiles(tiles, layout, CV_8UC3);
  ASSERT_EQ(spliced.size(), image.size());
  EXPECT_EQ(cv::norm(spliced, image, cv::NORM_INF), 0.0);
}

TEST(Segmentation2dTiling, ArchitectureStatsFollowTheSpec) {
  // segnet-lite by hand: convs 3->32 (stride 2), 32->32, 32->64, 64->64, 64->64 and the
  // mirrored decoder 64->64, 64->64, 64->32, 32->32, 32->2 (classifier with bias, the rest with BN).
  const std::int64_t lite = (3 * 32 * 9 + 64) + (32 * 32 * 9 + 64) + (32 * 64 * 9 + 128) + (64 * 64 * 9 + 128) +
                            (64 * 64 * 9 + 128) + (64 * 64 * 9 + 128) + (64 * 64 * 9 + 128) + (64 * 32 * 9 + 64) +
                            (32 * 32 * 9 + 64) + (32 * 2 * 9 + 2);
  EXPECT_EQ(ComputeStats(Architecture::kSegNetLite).parameters, lite);
  // The stem runs at 180x240: the first two convs alone take 2 * 9 * (3 + 32) * 32 * 180 * 240 FLOPs.
  EXPECT_GT(ComputeStats(Architecture::kSegNetLite).flops_per_tile, 2.0 * 9 * (3 + 32) * 32 * 180 * 240);
  // The paper's SegNet has ~29.4 M parameters (13 VGG16 convs and their mirror).
  EXPECT_NEAR(ComputeStats(Architecture::kSegNet).parameters / 1e6, 29.4, 0.1);
  EXPECT_EQ(ParseArchitecture("segnet", "model.pt"), Architecture::kSegNet);
  EXPECT_THROW(ParseArchitecture("unet", "model.pt"), InputError);
  for (const auto& [architecture, name] : ArchitectureNames()) {
    EXPECT_EQ(ParseArchitecture(ToString(architecture), "model.pt"), architecture) << name;
  }
}

}  // namespace
}  // namespace panicle3d::segmentation2d
