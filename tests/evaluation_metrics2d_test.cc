// 2D metrics on hand-made masks against hand-computed numbers.
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/evaluation/metrics2d.h"
#include "test_support.h"

namespace panicle3d::evaluation {
namespace {

// 4x4: truth foreground = 5 pixels, prediction = 4 pixels of which 3 are right.
void HandMadeMasks(cv::Mat* predicted, cv::Mat* truth) {
  *truth = cv::Mat::zeros(4, 4, CV_8UC1);
  *predicted = cv::Mat::zeros(4, 4, CV_8UC1);
  for (auto [x, y] : {std::pair{0, 0}, {1, 0}, {2, 0}, {0, 1}, {1, 1}}) truth->at<unsigned char>(y, x) = 255;
  for (auto [x, y] : {std::pair{0, 0}, {1, 0}, {2, 0}, {3, 3}}) predicted->at<unsigned char>(y, x) = 255;
}

TEST(EvaluationMetrics2d, HandComputedCounts) {
  cv::Mat predicted, truth;
  HandMadeMasks(&predicted, &truth);
  const MaskMetrics m = CompareMasks(predicted, truth);
  EXPECT_EQ(m.true_positive, 3);
  EXPECT_EQ(m.false_positive, 1);
  EXPECT_EQ(m.false_negative, 2);
  EXPECT_EQ(m.true_negative, 10);
  EXPECT_DOUBLE_EQ(m.precision, 0.75);
  EXPECT_DOUBLE_EQ(m.recall, 0.6);
  EXPECT_DOUBLE_EQ(m.iou, 0.5);
  EXPECT_NEAR(m.f_measure, 2 * 0.75 * 0.6 / 1.35, 1e-12);
}

TEST(EvaluationMetrics2d, EmptyMasksAreConventional) {
  const cv::Mat empty = cv::Mat::zeros(3, 3, CV_8UC1);
  cv::Mat one = empty.clone();
  one.at<unsigned char>(1, 1) = 1;
  const MaskMetrics both_empty = CompareMasks(empty, empty);
  EXPECT_EQ(both_empty.iou, 1.0);
  EXPECT_EQ(both_empty.f_measure, 1.0);
  const MaskMetrics missed = CompareMasks(empty, one);
  EXPECT_EQ(missed.precision, 0.0);
  EXPECT_EQ(missed.recall, 0.0);
  EXPECT_EQ(missed.f_measure, 0.0);
  EXPECT_THROW(CompareMasks(empty, cv::Mat::zeros(2, 3, CV_8UC1)), InputError);
}

TEST(EvaluationMetrics2d, FoldersGiveMeanOfImagesAndJson) {
  testing::ScratchDir dir;
  std::filesystem::create_directories(dir / "pred");
  std::filesystem::create_directories(dir / "truth");
  cv::Mat predicted, truth;
  HandMadeMasks(&predicted, &truth);
  WriteMask(dir / "pred/a.png", predicted);
  WriteMask(dir / "truth/a.png", truth);
  WriteMask(dir / "pred/b.png", truth);  // perfect
  WriteMask(dir / "truth/b.png", truth);
  const Evaluate2dResult r = Evaluate2d({dir / "pred", dir / "truth", {}});
  ASSERT_EQ(r.images.size(), 2u);
  EXPECT_EQ(r.images[0].name, "a.png");
  EXPECT_DOUBLE_EQ(r.mean.precision, (0.75 + 1.0) / 2);
  EXPECT_DOUBLE_EQ(r.mean.recall, (0.6 + 1.0) / 2);
  EXPECT_DOUBLE_EQ(r.mean.iou, (0.5 + 1.0) / 2);
  EXPECT_EQ(r.mean.true_positive, 3 + 5);
  const nlohmann::json json = ToJson(r);
  EXPECT_DOUBLE_EQ(json["mean"]["iou"].get<double>(), 0.75);
  EXPECT_EQ(json["images"][1]["name"], "b.png");
  EXPECT_TRUE(r.truth_without_prediction.empty());

  // Truth without a prediction is left out of the mean and listed (the CLI warns).
  WriteMask(dir / "truth/z.png", truth);
  const Evaluate2dResult partial = Evaluate2d({dir / "pred", dir / "truth", {}});
  EXPECT_EQ(partial.images.size(), 2u);
  EXPECT_DOUBLE_EQ(partial.mean.iou, 0.75);
  EXPECT_EQ(partial.truth_without_prediction, std::vector<std::string>{"z.png"});
  EXPECT_EQ(ToJson(partial)["truth_without_prediction"][0], "z.png");
  // With json_path the same JSON is written, as `evaluate 2d --json` does.
  Evaluate2d({dir / "pred", dir / "truth", dir / "metrics.json"});
  std::ifstream written(dir / "metrics.json");
  EXPECT_EQ(nlohmann::json::parse(written), ToJson(partial));

  WriteMask(dir / "pred/c.png", truth);  // no truth for c
  try {
    Evaluate2d({dir / "pred", dir / "truth", {}});
    FAIL() << "missing truth accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c.png"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace panicle3d::evaluation
