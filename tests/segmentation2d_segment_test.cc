// Segment: output masks have the views' size and stay inside the silhouette; tiles
// without a silhouette pixel are skipped; the reduction follows the training scale.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/segmentation2d/architecture.h"
#include "panicle3d/segmentation2d/segment.h"
#include "panicle3d/segmentation2d/segnet_model.h"
#include "panicle3d/silhouette/silhouettes_stage.h"
#include "test_support.h"

namespace panicle3d::segmentation2d {
namespace {

// An untrained segnet-lite for 800x600 views in dir/model.pt, reading dir/images and
// writing dir/out.
SegmentOptions UntrainedModelOptions(const testing::ScratchDir& dir) {
  SegNetModel model = SegNetModel::Create(Architecture::kSegNetLite, 2);
  model.set_training_image_size({800, 600});
  model.Save(dir / "model.pt");
  SegmentOptions options;
  options.model_path = dir / "model.pt";
  options.images_dir = dir / "images";
  options.out_dir = dir / "out";
  return options;
}

TEST(Segmentation2dSegment, SkipsBackgroundTilesAndKeepsInsideSilhouette) {
  testing::ScratchDir dir;
  std::filesystem::create_directories(dir / "images");
  std::filesystem::create_directories(dir / "silhouettes");
  // 800x600 -> 3x2 tiles of 360x480; the silhouette touches tiles 0 and 4 only.
  for (int v = 0; v < 2; ++v) {
    cv::Mat image(600, 800, CV_8UC3);
    cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(256));
    WriteImage(dir / "images" / ("view_" + std::to_string(v) + ".png"), image);
    cv::Mat silhouette = cv::Mat::zeros(600, 800, CV_8UC1);
    cv::rectangle(silhouette, cv::Rect(10, 10, 100, 100), cv::Scalar(255), cv::FILLED);
    cv::rectangle(silhouette, cv::Rect(400, 500, 50, 50), cv::Scalar(255), cv::FILLED);
    WriteMask(dir / "silhouettes" / ("view_" + std::to_string(v) + ".png"), silhouette);
  }
  SegmentOptions options = UntrainedModelOptions(dir);
  options.silhouettes_dir = dir / "silhouettes";
  options.batch_size = 1;
  const SegmentResult r = Segment(options);
  EXPECT_EQ(r.images, 2);
  EXPECT_EQ(r.reduction, 1);
  EXPECT_EQ(r.tiles_total, 12);
  EXPECT_EQ(r.tiles_inferred, 4);
  const cv::Mat silhouette = ReadMask(dir / "silhouettes/view_0.png");
  const cv::Mat mask = ReadMask(dir / "out/view_0.png", {800, 600});
  EXPECT_EQ(cv::countNonZero(mask & ~silhouette), 0);

  // A silhouette of the wrong size names the file.
  WriteMask(dir / "silhouettes/view_1.png", cv::Mat::zeros(10, 10, CV_8UC1));
  try {
    Segment(options);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("view_1.png"), std::string::npos) << e.what();
  }
}

// The mask is exactly "probability > threshold" of the net's output, at any threshold.
TEST(Segmentation2dSegment, PanicleThresholdCutsTheNetsProbability) {
  testing::ScratchDir dir;
  std::filesystem::create_directories(dir / "images");
  std::filesystem::create_directories(dir / "silhouettes");
  cv::Mat image(kTileHeight, kTileWidth, CV_8UC3);  // one tile, decoded at 1/1
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(256));
  WriteImage(dir / "images" / "view_0.png", image);
  WriteMask(dir / "silhouettes" / "view_0.png", cv::Mat(image.size(), CV_8UC1, cv::Scalar(255)));
  SegmentOptions options = UntrainedModelOptions(dir);
  options.silhouettes_dir = dir / "silhouettes";
  const cv::Mat probability = SegNetModel::Load(options.model_path).PredictPanicleProbability({image}).front();
  double lowest = 0, highest = 0;
  cv::minMaxLoc(probability, &lowest, &highest);
  ASSERT_LT(lowest + 20, highest) << "an untrained net this flat would not test the threshold";
  int previous = int(image.total()) + 1;
  for (const double threshold : {0.3, 0.5, 0.7}) {
    options.panicle_threshold = threshold;
    Segment(options);
    const cv::Mat mask = ReadMask(dir / "out" / "view_0.png", image.size());
    const cv::Mat expected = probability > std::floor(255 * threshold);
    EXPECT_EQ(cv::countNonZero(mask != expected), 0) << "threshold " << threshold;
    EXPECT_LT(cv::countNonZero(mask), previous) << "threshold " << threshold << " selected no fewer pixels";
    previous = cv::countNonZero(mask);
    std::filesystem::remove_all(dir / "out");
  }
  options.panicle_threshold = 1.0;
  EXPECT_THROW(Segment(options), InputError);
}

// keep_masks hands back exactly the masks written (run votes with them instead of
// decoding the PNGs again): same stems in file order, same 0/255 pixels, also with
// silhouette files stored as 0/1.
TEST(Segmentation2dSegment, KeptMasksAreTheMasksWritten) {
  testing::ScratchDir dir;
  std::filesystem::create_directories(dir / "images");
  std::filesystem::create_directories(dir / "silhouettes");
  for (int v = 0; v < 3; ++v) {
    cv::Mat image(600, 800, CV_8UC3);
    cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(256));
    WriteImage(dir / "images" / ("view_" + std::to_string(v) + ".png"), image);
    cv::Mat silhouette = cv::Mat::zeros(600, 800, CV_8UC1);
    cv::rectangle(silhouette, cv::Rect(50 * v, 20, 500, 400), cv::Scalar(1), cv::FILLED);
    cv::imwrite((dir / "silhouettes" / ("view_" + std::to_string(v) + ".png")).string(), silhouette);
  }
  SegmentOptions options = UntrainedModelOptions(dir);
  options.silhouettes_dir = dir / "silhouettes";
  options.panicle_threshold = 0.3;
  options.keep_masks = true;
  const SegmentResult r = Segment(options);
  ASSERT_EQ(r.masks.size(), 3u);
  for (int v = 0; v < 3; ++v) {
    const std::string stem = "view_" + std::to_string(v);
    EXPECT_EQ(r.masks[v].first, stem);
    const cv::Mat& kept = r.masks[v].second;
    const cv::Mat written = ReadMask(dir / "out" / (stem + ".png"), {800, 600});
    ASSERT_EQ(kept.type(), CV_8UC1);
    ASSERT_EQ(kept.size(), written.size());
    EXPECT_GT(cv::countNonZero(written), 0) << "an empty mask would not test the values";
    EXPECT_EQ(cv::countNonZero(kept != written), 0) << stem;
  }
  options.keep_masks = false;
  options.out_dir = dir / "out-plain";
  EXPECT_TRUE(Segment(options).masks.empty());
}

// A dark booth (eq. 1 rejects it) with two bright green plant patches, 800x600:
// images/view_0.png; returns the plant's mask.
cv::Mat WriteBoothView(const testing::ScratchDir& dir) {
  std::filesystem::create_directories(dir / "images");
  cv::Mat image(600, 800, CV_8UC3, cv::Scalar(40, 10, 10));  // BGR: blue-ish dark
  cv::Mat plant = cv::Mat::zeros(600, 800, CV_8UC1);
  for (const cv::Rect& r : {cv::Rect(10, 10, 100, 100), cv::Rect(400, 500, 50, 50)}) {
    cv::rectangle(image, r, cv::Scalar(60, 200, 120), cv::FILLED);
    cv::rectangle(plant, r, cv::Scalar(255), cv::FILLED);
  }
  WriteImage(dir / "images" / "view_0.png", image);
  return plant;
}

// With compute_silhouettes off (how `run` calls it), eq. 1 on the decoded image decides
// which tiles to skip.
TEST(Segmentation2dSegment, SkipsTilesWithoutPlantColour) {
  testing::ScratchDir dir;
  const cv::Mat plant = WriteBoothView(dir);
  SegmentOptions options = UntrainedModelOptions(dir);
  options.compute_silhouettes = false;
  options.skip_by_colour = silhouette::SilhouetteOptions{};
  const SegmentResult r = Segment(options);
  EXPECT_EQ(r.tiles_total, 6);
  EXPECT_EQ(r.tiles_inferred, 2);
  // The masks stay inside the colour silhouette too (an untrained net marks pixels anywhere).
  EXPECT_EQ(cv::countNonZero(ReadMask(dir / "out/view_0.png", {800, 600}) & ~plant), 0);
  options.skip_by_colour.reset();
  options.out_dir = dir / "out-all";
  EXPECT_EQ(Segment(options).tiles_inferred, 6);
}

// The default call: no silhouettes folder, so each view's silhouette is computed at full
// size with the silhouette options, exactly as `panicle3d silhouettes` writes it; the
// masks equal those made with that folder given. no_silhouettes keeps the raw net output,
// booth included; the background method needs its photo.
TEST(Segmentation2dSegment, WithoutSilhouettesTheyAreComputedFromTheViews) {
  testing::ScratchDir dir;
  const cv::Mat plant = WriteBoothView(dir);
  SegmentOptions options = UntrainedModelOptions(dir);
  const SegmentResult computed = Segment(options);
  EXPECT_EQ(computed.tiles_inferred, 2);
  const cv::Mat mask = ReadMask(dir / "out/view_0.png", {800, 600});
  EXPECT_EQ(cv::countNonZero(mask & ~plant), 0);

  silhouette::SilhouettesOptions written;
  written.images_dir = dir / "images";
  written.out_dir = dir / "silhouettes";
  silhouette::ComputeSilhouettes(written);
  SegmentOptions given = options;
  given.silhouettes_dir = dir / "silhouettes";
  given.out_dir = dir / "out-given";
  EXPECT_EQ(Segment(given).tiles_inferred, 2);
  EXPECT_EQ(cv::countNonZero(ReadMask(dir / "out-given/view_0.png", {800, 600}) != mask), 0);

  SegmentOptions raw = options;
  raw.compute_silhouettes = false;
  raw.out_dir = dir / "out-raw";
  EXPECT_EQ(Segment(raw).tiles_inferred, 6);
  EXPECT_GT(cv::countNonZero(ReadMask(dir / "out-raw/view_0.png", {800, 600}) & ~plant), 0)
      << "an untrained net marks booth pixels too; without that this test would not see the silhouette";

  SegmentOptions booth = options;
  booth.silhouette.method = silhouette::SilhouetteMethod::kBackground;
  booth.out_dir = dir / "out-booth";
  try {
    Segment(booth);
    FAIL() << "accepted the background method without a photo";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("background:", 0), 0u) << e.what();
  }
  WriteImage(dir / "booth.png", cv::Mat(600, 800, CV_8UC3, cv::Scalar(40, 10, 10)));
  booth.background = dir / "booth.png";
  Segment(booth);
  EXPECT_EQ(cv::countNonZero(ReadMask(dir / "out-booth/view_0.png", {800, 600}) & ~plant), 0);
  EXPECT_FALSE(std::filesystem::exists(dir / "out-booth-small"));
  WriteImage(dir / "small.png", cv::Mat(60, 80, CV_8UC3, cv::Scalar(40, 10, 10)));
  booth.background = dir / "small.png";
  booth.out_dir = dir / "out-booth-small";
  EXPECT_THROW(Segment(booth), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "out-booth-small")) << "a refused run left its folder";
}

TEST(Segmentation2dSegment, ReductionMatchesTrainingScale) {
  EXPECT_EQ(MatchingReduction(6000, 1500), 4);
  EXPECT_EQ(MatchingReduction(6000, 2000), 4);  // 1500 is nearer 2000 than 3000 in ratio
  EXPECT_EQ(MatchingReduction(3000, 1500), 2);
  EXPECT_EQ(MatchingReduction(1500, 1500), 1);
  EXPECT_EQ(MatchingReduction(1200, 0), 1);
}

}  // namespace
}  // namespace panicle3d::segmentation2d
