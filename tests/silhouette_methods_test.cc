// Silhouette methods: eq. 1 on hand-made pixels (b = 0 included), HSV range, background
// difference with clean-up, blob removal, and the folder stage / CLI.
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/options.h"
#include "panicle3d/silhouette/silhouette.h"
#include "panicle3d/silhouette/silhouettes_stage.h"
#include "test_support.h"

namespace panicle3d::silhouette {
namespace {

TEST(SilhouetteEq1, HandMadePixels) {
  // (b, g, r)
  EXPECT_TRUE(IsPlantPixelEq1(10, 50, 50, 80));    // green-yellow, bright
  EXPECT_TRUE(IsPlantPixelEq1(30, 30, 30, 80));    // g/b = r/b = 1 passes, sum 90
  EXPECT_FALSE(IsPlantPixelEq1(26, 26, 28, 80));   // sum 80 is not > 80
  EXPECT_FALSE(IsPlantPixelEq1(60, 59, 200, 80));  // g/b < 1
  EXPECT_FALSE(IsPlantPixelEq1(60, 200, 59, 80));  // r/b < 1
  EXPECT_FALSE(IsPlantPixelEq1(200, 20, 10, 80));  // blue booth
  // b = 0: both ratios are +inf (or 0/0), the sum decides.
  EXPECT_TRUE(IsPlantPixelEq1(0, 0, 81, 80));
  EXPECT_TRUE(IsPlantPixelEq1(0, 81, 0, 80));
  EXPECT_TRUE(IsPlantPixelEq1(0, 40, 41, 80));
  EXPECT_FALSE(IsPlantPixelEq1(0, 40, 40, 80));
  EXPECT_FALSE(IsPlantPixelEq1(0, 0, 0, 0));  // sum 0 is not > 0
  EXPECT_TRUE(IsPlantPixelEq1(255, 255, 255, 80));
}

TEST(SilhouetteEq1, ImageMaskMatchesThePixelRule) {
  cv::Mat bgr(37, 53, CV_8UC3);
  cv::randu(bgr, 0, 256);
  bgr.at<cv::Vec3b>(0, 0) = {0, 50, 50};
  SilhouetteOptions o;
  o.min_sum = 120;
  const cv::Mat mask = ComputeSilhouette(bgr, o);
  int plant = 0;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      const bool expected = IsPlantPixelEq1(p[0], p[1], p[2], 120);
      ASSERT_EQ(mask.at<std::uint8_t>(y, x), expected ? 255 : 0) << x << "," << y;
      plant += expected;
    }
  EXPECT_GT(plant, 50);
  EXPECT_EQ(mask.at<std::uint8_t>(0, 0), 0);  // sum 100 <= 120
}

TEST(SilhouetteMethods, HsvRangeKeepsGreenAndYellowOnly) {
  cv::Mat bgr(2, 3, CV_8UC3);
  bgr.at<cv::Vec3b>(0, 0) = {40, 180, 60};    // green
  bgr.at<cv::Vec3b>(0, 1) = {30, 200, 220};   // yellow
  bgr.at<cv::Vec3b>(0, 2) = {200, 60, 30};    // blue
  bgr.at<cv::Vec3b>(1, 0) = {20, 25, 22};     // dark
  bgr.at<cv::Vec3b>(1, 1) = {220, 220, 220};  // white wall
  bgr.at<cv::Vec3b>(1, 2) = {40, 40, 200};    // red
  SilhouetteOptions o;
  o.method = SilhouetteMethod::kHsv;
  const cv::Mat mask = ComputeSilhouette(bgr, o);
  EXPECT_EQ(mask.at<std::uint8_t>(0, 0), 255);
  EXPECT_EQ(mask.at<std::uint8_t>(0, 1), 255);
  EXPECT_EQ(mask.at<std::uint8_t>(0, 2), 0);
  EXPECT_EQ(mask.at<std::uint8_t>(1, 0), 0);
  EXPECT_EQ(mask.at<std::uint8_t>(1, 1), 0);
  EXPECT_EQ(mask.at<std::uint8_t>(1, 2), 0);
}

TEST(SilhouetteMethods, BackgroundDifferenceWithCleanup) {
  // A white booth (where eq. 1 fails), a plant patch, and one isolated noisy pixel.
  const cv::Mat background(40, 40, CV_8UC3, cv::Scalar(235, 240, 238));
  cv::Mat image = background.clone();
  cv::rectangle(image, cv::Rect(10, 12, 9, 15), cv::Scalar(60, 170, 90), cv::FILLED);
  image.at<cv::Vec3b>(35, 35) = {120, 120, 120};
  SilhouetteOptions o;
  o.method = SilhouetteMethod::kBackground;
  const cv::Mat mask = ComputeSilhouette(image, o, background);
  EXPECT_EQ(cv::countNonZero(mask(cv::Rect(10, 12, 9, 15))), 9 * 15);
  EXPECT_EQ(cv::countNonZero(mask), 9 * 15);  // the speck is opened away
  o.cleanup_radius_px = 0;
  EXPECT_EQ(cv::countNonZero(ComputeSilhouette(image, o, background)), 9 * 15 + 1);
  EXPECT_THROW(ComputeSilhouette(image, o, cv::Mat(20, 20, CV_8UC3)), InputError);
  EXPECT_THROW(ComputeSilhouette(image, o), InputError);
}

TEST(SilhouetteMethods, MinBlobRemovesSpecksOnly) {
  cv::Mat bgr(30, 30, CV_8UC3, cv::Scalar(200, 10, 10));  // blue: background
  cv::rectangle(bgr, cv::Rect(2, 2, 6, 6), cv::Scalar(20, 200, 120), cv::FILLED);
  bgr.at<cv::Vec3b>(20, 20) = {20, 200, 120};
  bgr.at<cv::Vec3b>(21, 21) = {20, 200, 120};  // diagonal neighbour: one 2-pixel blob
  SilhouetteOptions o;
  EXPECT_EQ(cv::countNonZero(ComputeSilhouette(bgr, o)), 38);
  o.min_blob_px = 3;
  const cv::Mat mask = ComputeSilhouette(bgr, o);
  EXPECT_EQ(cv::countNonZero(mask), 36);
  EXPECT_EQ(mask.at<std::uint8_t>(20, 20), 0);
}

TEST(SilhouetteMethods, OptionsAreChecked) {
  SilhouetteOptions o;
  o.min_sum = -1;
  EXPECT_THROW(o.Check(), InputError);
  o = SilhouetteOptions();
  o.hsv_low_h = 120;
  o.hsv_high_h = 100;
  EXPECT_THROW(o.Check(), InputError);
  OptionSet set = OptionSet::Declared(&o);
  EXPECT_THROW(set.FromJson({{"method", "otsu"}}, "test"), OptionError);
  set.FromJson({{"method", "hsv"}}, "test");
  EXPECT_EQ(o.method, SilhouetteMethod::kHsv);
  EXPECT_EQ(ToString(o.method), "hsv");
}

TEST(SilhouetteStage, FolderAndCli) {
  testing::ScratchDir scratch;
  const auto images = scratch / "images";
  std::filesystem::create_directories(images);
  cv::Mat plant(20, 30, CV_8UC3, cv::Scalar(120, 20, 10));
  cv::rectangle(plant, cv::Rect(5, 5, 4, 7), cv::Scalar(40, 180, 150), cv::FILLED);
  WriteImage(images / "a.png", plant);
  WriteImage(images / "b.png", cv::Mat(20, 30, CV_8UC3, cv::Scalar(120, 20, 10)));
  SilhouettesOptions o;
  o.images_dir = images;
  o.out_dir = scratch / "masks";
  const SilhouettesResult r = ComputeSilhouettes(o);
  EXPECT_EQ(r.images, 2);
  EXPECT_EQ(r.plant_pixels, (std::vector<std::uint64_t>{28, 0}));
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("b.png"), std::string::npos);
  EXPECT_EQ(cv::countNonZero(ReadMask(scratch / "masks" / "a.png")), 28);

  const auto ok = testing::RunCli("silhouettes --images " + images.string() + " --out " + (scratch / "cli").string() +
                                      " --min-sum 100",
                                  scratch.path());
  EXPECT_EQ(ok.exit_code, 0) << ok.stderr_text;
  EXPECT_TRUE(std::filesystem::exists(scratch / "cli" / "b.png"));
  EXPECT_NE(ok.stderr_text.find("b.png: no plant pixel"), std::string::npos) << ok.stderr_text;
  const auto bad = testing::RunCli("silhouettes --images " + images.string() + " --out " + (scratch / "bad").string() +
                                       " --method background",
                                   scratch.path());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.stderr_text.find("--background"), std::string::npos) << bad.stderr_text;
}

}  // namespace
}  // namespace panicle3d::silhouette
