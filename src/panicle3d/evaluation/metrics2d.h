#pragma once
// Pixel-wise accuracy of predicted foreground masks against truth masks (paper section
// 3.1: precision, recall, IoU and F-measure of the panicle class, per image and mean).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::evaluation {

struct MaskMetrics {
  std::int64_t true_positive = 0, false_positive = 0, false_negative = 0, true_negative = 0;
  // precision = TP/(TP+FP), recall = TP/(TP+FN), IoU = TP/(TP+FP+FN), F = 2PR/(P+R).
  // An empty denominator means there was nothing to get wrong: the value is 1 when
  // neither mask has foreground, otherwise 0.
  double precision = 0, recall = 0, iou = 0, f_measure = 0;
};

// Both CV_8UC1 of one size, foreground = non-zero. Throws InputError otherwise.
MaskMetrics CompareMasks(const cv::Mat& predicted, const cv::Mat& truth);

struct Evaluate2dOptions {
  std::filesystem::path pred_dir;   // predicted masks <stem>.png (required)
  std::filesystem::path truth_dir;  // truth masks with the same stems (required)
  std::filesystem::path json_path;  // also write ToJson(result) here (empty: not)

  void Declare(OptionSet& set);
  void Check() const;
};

struct ImageMetrics {
  std::string name;  // file name of the predicted mask
  MaskMetrics metrics;
};

struct Evaluate2dResult {
  std::vector<ImageMetrics> images;
  // Means over images of the per-image precision, recall, IoU and F (the paper's averages);
  // the counts are sums.
  MaskMetrics mean;
  // Truth masks with no prediction of the same name (e.g. only the voting views were
  // segmented): not in the mean, which the caller should say.
  std::vector<std::string> truth_without_prediction;
};

// Every PNG in pred_dir is compared with truth_dir/<same name>. Throws InputError when a
// truth mask is missing, of another size, or a mask has values other than 0/1/255, or
// when json_path cannot be written (checked before the masks are read).
Evaluate2dResult Evaluate2d(const Evaluate2dOptions& options);

nlohmann::json ToJson(const Evaluate2dResult& result);

}  // namespace panicle3d::evaluation
