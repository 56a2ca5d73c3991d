#include "panicle3d/evaluation/metrics2d.h"

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/core/options.h"

namespace panicle3d::evaluation {

namespace fs = std::filesystem;

namespace {

double Ratio(std::int64_t numerator, std::int64_t denominator, bool nothing_to_find) {
  if (denominator == 0) return nothing_to_find ? 1.0 : 0.0;
  return double(numerator) / double(denominator);
}

void FillRatios(MaskMetrics* m) {
  const bool nothing = m->true_positive + m->false_positive + m->false_negative == 0;
  m->precision = Ratio(m->true_positive, m->true_positive + m->false_positive, nothing);
  m->recall = Ratio(m->true_positive, m->true_positive + m->false_negative, nothing);
  m->iou = Ratio(m->true_positive, m->true_positive + m->false_positive + m->false_negative, nothing);
  m->f_measure = m->precision + m->recall > 0 ? 2 * m->precision * m->recall / (m->precision + m->recall) : 0.0;
}

nlohmann::json MetricsJson(const MaskMetrics& m) {
  return {{"precision", m.precision},
          {"recall", m.recall},
          {"iou", m.iou},
          {"f_measure", m.f_measure},
          {"true_positive", m.true_positive},
          {"false_positive", m.false_positive},
          {"false_negative", m.false_negative},
          {"true_negative", m.true_negative}};
}

}  // namespace

MaskMetrics CompareMasks(const cv::Mat& predicted, const cv::Mat& truth) {
  if (predicted.type() != CV_8UC1 || truth.type() != CV_8UC1 || predicted.size() != truth.size()) {
    ThrowInputError("masks to compare must be 8-bit single-channel of one size (got {}x{} and {}x{})", predicted.cols,
                    predicted.rows, truth.cols, truth.rows);
  }
  MaskMetrics m;
  for (int y = 0; y < truth.rows; ++y) {
    const unsigned char* p = predicted.ptr<unsigned char>(y);
    const unsigned char* t = truth.ptr<unsigned char>(y);
    for (int x = 0; x < truth.cols; ++x) {
      const bool pf = p[x] != 0, tf = t[x] != 0;
      m.true_positive += pf && tf;
      m.false_positive += pf && !tf;
      m.false_negative += !pf && tf;
      m.true_negative += !pf && !tf;
    }
  }
  FillRatios(&m);
  return m;
}

Evaluate2dResult Evaluate2d(const Evaluate2dOptions& options) {
  options.Check();
  // Before the work, not only when writing.
  if (!options.json_path.empty()) CheckWritableFile(options.json_path);
  Evaluate2dResult result;
  for (const fs::path& pred : ListImages(options.pred_dir)) {
    if (pred.extension() != ".png") continue;
    const fs::path truth_path = options.truth_dir / pred.filename();
    if (!fs::is_regular_file(truth_path)) {
      ThrowInputError("{}: no truth mask {} for this prediction; add it or remove the prediction", pred.string(),
                      truth_path.string());
    }
    const cv::Mat truth = ReadMask(truth_path);
    const cv::Mat predicted = ReadMask(pred, truth.size());
    result.images.push_back({pred.filename().string(), CompareMasks(predicted, truth)});
  }
  if (result.images.empty()) {
    ThrowOptionError("pred", "{}: no .png mask to evaluate; run panicle3d segment first", options.pred_dir.string());
  }
  for (const fs::path& truth : ListImages(options.truth_dir)) {
    if (truth.extension() == ".png" && !fs::is_regular_file(options.pred_dir / truth.filename())) {
      result.truth_without_prediction.push_back(truth.filename().string());
    }
  }
  MaskMetrics& mean = result.mean;
  for (const ImageMetrics& image : result.images) {
    mean.true_positive += image.metrics.true_positive;
    mean.false_positive += image.metrics.false_positive;
    mean.false_negative += image.metrics.false_negative;
    mean.true_negative += image.metrics.true_negative;
    mean.precision += image.metrics.precision;
    mean.recall += image.metrics.recall;
    mean.iou += image.metrics.iou;
    mean.f_measure += image.metrics.f_measure;
  }
  const double n = static_cast<double>(result.images.size());
  mean.precision /= n;
  mean.recall /= n;
  mean.iou /= n;
  mean.f_measure /= n;
  if (!options.json_path.empty()) WriteBytesAtomically(options.json_path, JsonText(ToJson(result)));
  return result;
}

nlohmann::json ToJson(const Evaluate2dResult& result) {
  nlohmann::json images = nlohmann::json::array();
  for (const ImageMetrics& image : result.images) {
    nlohmann::json entry = MetricsJson(image.metrics);
    entry["name"] = image.name;
    images.push_back(entry);
  }
  return {{"images", images},
          {"mean", MetricsJson(result.mean)},
          {"truth_without_prediction", result.truth_without_prediction}};
}

}  // namespace panicle3d::evaluation
