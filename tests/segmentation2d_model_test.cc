// SegNet model handle: parameter count, save/load round trip, bad model files, and a
// tiny training run that must overfit (loss falls, IoU rises) and resume exactly.
#include <cmath>
#include <cstdint>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/options.h"
#include "panicle3d/segmentation2d/segnet_model.h"
#include "panicle3d/segmentation2d/train.h"
#include "test_support.h"

namespace panicle3d::segmentation2d {
namespace {

std::vector<cv::Mat> RandomTiles(int n, int seed) {
  cv::theRNG().state = seed;
  std::vector<cv::Mat> tiles;
  for (int i = 0; i < n; ++i) {
    cv::Mat tile(kTileHeight, kTileWidth, CV_8UC3);
    cv::randu(tile, cv::Scalar::all(0), cv::Scalar::all(256));
    tiles.push_back(tile);
  }
  return tiles;
}

TEST(Segmentation2dModel, ParameterCountMatchesTheSpec) {
  for (Architecture a : {Architecture::kSegNetLite, Architecture::kSegNet}) {
    EXPECT_EQ(SegNetModel::Create(a, 1).CountParameters(), ComputeStats(a).parameters) << ToString(a);
  }
}

TEST(Segmentation2dModel, SaveLoadRoundTripGivesIdenticalOutputs) {
  testing::ScratchDir dir;
  SegNetModel model = SegNetModel::Create(Architecture::kSegNetLite, 5);
  model.set_training_image_size({1500, 1000});
  const std::vector<cv::Mat> tiles = RandomTiles(2, 3);
  const std::vector<cv::Mat> before = model.PredictPanicleProbability(tiles);
  model.Save(dir / "m.pt");
  const SegNetModel loaded = SegNetModel::Load(dir / "m.pt");
  EXPECT_EQ(loaded.architecture(), Architecture::kSegNetLite);
  EXPECT_EQ(loaded.training_image_size(), cv::Size(1500, 1000));
  const std::vector<cv::Mat> after = loaded.PredictPanicleProbability(tiles);
  ASSERT_EQ(after.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(after[i].size(), cv::Size(kTileWidth, kTileHeight));
    EXPECT_EQ(cv::norm(before[i], after[i], cv::NORM_INF), 0.0);
  }
  // The output is a probability map, not a constant.
  double low, high;
  cv::minMaxLoc(after[0], &low, &high);
  EXPECT_LT(low, high);
  // Same seed, same weights.
  const std::vector<cv::Mat> again = SegNetModel::Create(Architecture::kSegNetLite, 5).PredictPanicleProbability(tiles);
  EXPECT_EQ(cv::norm(before[0], again[0], cv::NORM_INF), 0.0);
}

TEST(Segmentation2dModel, BadModelFilesAreInputErrors) {
  testing::ScratchDir dir;
  auto expect_input_error = [](const std::filesystem::path& path, std::optional<Architecture> expected,
                               const std::string& fragment) {
    try {
      SegNetModel::Load(path, expected);
      FAIL() << path << " accepted";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(path.string()), std::string::npos) << message;
      EXPECT_NE(message.find(fragment), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  };
  expect_input_error(dir / "missing.pt", std::nullopt, "not found");
  std::ofstream(dir / "garbage.pt") << "this is not a torch archive";
  expect_input_error(dir / "garbage.pt", std::nullopt, "corrupt");
  SegNetModel::Create(Architecture::kSegNetLite, 1).Save(dir / "lite.pt");
  expect_input_error(dir / "lite.pt", Architecture::kSegNet, "segnet-lite");
  // A truncated copy of a real model.
  std::ifstream in(dir / "lite.pt", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(dir / "truncated.pt", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  expect_input_error(dir / "truncated.pt", std::nullopt, "truncated.pt");
}

// Two 360x480 "plants": dark green background with leaf strokes, and panicles drawn as
// clusters of small yellowish grains; the labels are the grain clusters' hulls.
void WriteToySet(const std::filesystem::path& dir, int images) {
  std::filesystem::create_directories(dir / "images");
  std::filesystem::create_directories(dir / "labels");
  cv::RNG rng(11);
  for (int i = 0; i < images; ++i) {
    cv::Mat image(kTileHeight, kTileWidth, CV_8UC3, cv::Scalar(40, 60, 45));
    cv::Mat label = cv::Mat::zeros(image.size(), CV_8UC1);
    for (int s = 0; s < 12; ++s) {
      cv::line(image, {rng.uniform(0, kTileWidth), rng.uniform(0, kTileHeight)},
               {rng.uniform(0, kTileWidth), rng.uniform(0, kTileHeight)}, cv::Scalar(40, 150, 60), 4);
    }
    for (int p = 0; p < 3; ++p) {
      const cv::Point centre(rng.uniform(40, kTileWidth - 40), rng.uniform(40, kTileHeight - 40));
      cv::circle(label, centre, 30, cv::Scalar(255), cv::FILLED);
      cv::circle(image, centre, 30, cv::Scalar(60, 170, 190), cv::FILLED);
      for (int g = 0; g < 40; ++g) {
        cv::circle(image, centre + cv::Point(rng.uniform(-26, 26), rng.uniform(-26, 26)), 3, cv::Scalar(80, 200, 230),
                   cv::FILLED);
      }
    }
    const std::string stem = "toy_" + std::to_string(i);
    WriteImage(dir / "images" / (stem + ".png"), image);
    WriteMask(dir / "labels" / (stem + ".png"), label);
  }
}

// Training on the toy set in `dir`, one tile per SGD step, IoU on the training tiles.
TrainOptions ToyTrainOptions(const testing::ScratchDir& dir, const std::string& model, int epochs, std::uint64_t seed) {
  TrainOptions options;
  options.images_dir = dir / "images";
  options.labels_dir = dir / "labels";
  options.out_path = dir / model;
  options.epochs = epochs;
  options.learning_rate = 0.05;
  options.batch_size = 1;
  options.validation_fraction = 0;
  options.seed = seed;
  return options;
}

TEST(Segmentation2dModel, TinyTrainingOverfitsAndResumesExactly) {
  testing::ScratchDir dir;
  // Four tiles, so four SGD steps per epoch: BatchNorm's running statistics (what the
  // evaluated IoU uses) trail the weights by ~10 steps.
  WriteToySet(dir.path(), 4);
  TrainOptions options = ToyTrainOptions(dir, "model.pt", 8, 3);
  options.class_weighting = ClassWeighting::kMedianFrequency;
  const TrainResult full = Train(options);
  ASSERT_EQ(full.epochs.size(), 8u);
  EXPECT_EQ(full.train_tiles, 4);
  EXPECT_LT(full.epochs.back().loss, 0.5 * full.epochs.front().loss);
  EXPECT_GT(full.epochs.back().validation_iou, full.epochs.front().validation_iou);
  EXPECT_GT(full.epochs.back().validation_iou, 0.6);
  EXPECT_TRUE(std::filesystem::exists(dir / "model.pt.ckpt"));

  // Stop after 4 epochs, resume to 8: the same model as the uninterrupted run.
  TrainOptions first_half = options;
  first_half.out_path = dir / "half.pt";
  first_half.epochs = 4;
  Train(first_half);
  TrainOptions second_half = first_half;
  second_half.epochs = 8;
  second_half.resume_path = dir / "half.pt.ckpt";
  const TrainResult resumed = Train(second_half);
  ASSERT_EQ(resumed.epochs.size(), 8u);
  EXPECT_DOUBLE_EQ(resumed.epochs.back().loss, full.epochs.back().loss);
  const std::vector<cv::Mat> tile = {ReadImage(dir / "images/toy_0.png")};
  const cv::Mat a = SegNetModel::Load(dir / "model.pt").PredictPanicleProbability(tile)[0];
  const cv::Mat b = SegNetModel::Load(dir / "half.pt").PredictPanicleProbability(tile)[0];
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);

  // A checkpoint of another architecture cannot be resumed with --arch segnet.
  TrainOptions wrong = second_half;
  wrong.architecture = Architecture::kSegNet;
  EXPECT_THROW(Train(wrong), InputError);
}

// With --silhouettes the loss counts plant pixels only: what the labels say off the plant
// cannot change the model, and a tile without a plant pixel is not trained on at all.
TEST(Segmentation2dModel, SilhouetteLossIgnoresOffPlantPixels) {
  testing::ScratchDir dir;
  WriteToySet(dir.path(), 1);
  // Make the image two tiles wide; the plant (silhouette) is the left tile's middle band.
  const cv::Mat toy = ReadImage(dir / "images/toy_0.png");
  cv::Mat wide, wide_label;
  cv::hconcat(toy, toy, wide);
  cv::Mat label = ReadMask(dir / "labels/toy_0.png", toy.size());
  cv::hconcat(label, label, wide_label);
  WriteImage(dir / "images/toy_0.png", wide);
  WriteMask(dir / "labels/toy_0.png", wide_label);
  cv::Mat silhouette = cv::Mat::zeros(wide.size(), CV_8UC1);
  silhouette(cv::Rect(0, kTileHeight / 4, kTileWidth, kTileHeight / 2)).setTo(255);
  std::filesystem::create_directories(dir / "silhouettes");
  WriteMask(dir / "silhouettes/toy_0.png", silhouette);

  TrainOptions options = ToyTrainOptions(dir, "a.pt", 3, 5);
  options.silhouettes_dir = dir / "silhouettes";
  const TrainResult a = Train(options);
  EXPECT_EQ(a.train_tiles, 1);  // the right tile holds no plant pixel

  // Flip every label outside the silhouette: same losses, same weights.
  cv::Mat flipped = wide_label.clone();
  cv::Mat outside;
  cv::bitwise_not(silhouette, outside);
  cv::Mat inverted;
  cv::bitwise_not(wide_label, inverted);
  inverted.copyTo(flipped, outside);
  WriteMask(dir / "labels/toy_0.png", flipped);
  options.out_path = dir / "b.pt";
  const TrainResult b = Train(options);
  ASSERT_EQ(a.epochs.size(), b.epochs.size());
  for (std::size_t e = 0; e < a.epochs.size(); ++e) {
    EXPECT_EQ(a.epochs[e].loss, b.epochs[e].loss) << "epoch " << e + 1;
    EXPECT_EQ(a.epochs[e].validation_iou, b.epochs[e].validation_iou) << "epoch " << e + 1;
  }
  const std::vector<cv::Mat> tile = {toy};
  const cv::Mat pa = SegNetModel::Load(dir / "a.pt").PredictPanicleProbability(tile)[0];
  const cv::Mat pb = SegNetModel::Load(dir / "b.pt").PredictPanicleProbability(tile)[0];
  EXPECT_EQ(cv::norm(pa, pb, cv::NORM_INF), 0.0);

  // Without --silhouettes those labels do count.
  options.silhouettes_dir.clear();
  options.out_path = dir / "c.pt";
  const TrainResult c = Train(options);
  EXPECT_EQ(c.train_tiles, 2);
  EXPECT_NE(c.epochs.front().loss, a.epochs.front().loss);

  // A missing silhouette is named.
  std::filesystem::remove(dir / "silhouettes/toy_0.png");
  options.silhouettes_dir = dir / "silhouettes";
  try {
    Train(options);
    FAIL() << "accepted a missing silhouette";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no silhouette"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("toy_0.png"), std::string::npos) << e.what();
  }
}

TEST(Segmentation2dModel, PolyScheduleDecaysFromTheGivenRate) {
  TrainOptions options;
  options.learning_rate = 0.02;
  options.epochs = 10;
  EXPECT_EQ(LearningRateOfEpoch(options, 1), 0.02);
  EXPECT_EQ(LearningRateOfEpoch(options, 10), 0.02);  // constant (paper) by default
  options.learning_rate_schedule = LearningRateSchedule::kPoly;
  EXPECT_EQ(LearningRateOfEpoch(options, 1), 0.02);
  EXPECT_NEAR(LearningRateOfEpoch(options, 6), 0.02 * std::pow(0.5, 0.9), 1e-15);
  EXPECT_NEAR(LearningRateOfEpoch(options, 10), 0.02 * std::pow(0.1, 0.9), 1e-15);
  OptionSet set = OptionSet::Declared(&options);
  set.FromJson({{"lr_schedule", "constant"}}, "test");
  EXPECT_EQ(options.learning_rate_schedule, LearningRateSchedule::kConstant);
  EXPECT_THROW(set.FromJson({{"lr_schedule", "cosine"}}, "test"), OptionError);
}

TEST(Segmentation2dModel, BadLabelsAreInputErrorsNamingTheFile) {
  testing::ScratchDir dir;
  WriteToySet(dir.path(), 1);
  TrainOptions options;
  options.images_dir = dir / "images";
  options.labels_dir = dir / "labels";
  options.out_path = dir / "model.pt";
  options.epochs = 1;
  auto expect_error = [&](const std::string& fragment1, const std::string& fragment2) {
    try {
      Train(options);
      FAIL() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment1), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment2), std::string::npos) << e.what();
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "model.pt"));
  };
  const auto label = dir / "labels/toy_0.png";
  cv::Mat grey(kTileHeight, kTileWidth, CV_8UC1, cv::Scalar(0));
  grey.at<unsigned char>(5, 7) = 128;
  std::vector<unsigned char> png;
  cv::imencode(".png", grey, png);
  std::ofstream(label, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), png.size());
  expect_error("toy_0.png", "128");
  WriteMask(label, cv::Mat::zeros(100, 100, CV_8UC1));
  expect_error("toy_0.png", "100x100");
  std::filesystem::remove(label);
  expect_error("toy_0", "no label");
  std::filesystem::remove(dir / "images/toy_0.png");  // an empty training set
  EXPECT_THROW(Train(options), InputError);
}

}  // namespace
}  // namespace panicle3d::segmentation2d
