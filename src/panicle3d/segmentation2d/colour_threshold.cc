#include "panicle3d/segmentation2d/colour_threshold.h"

#include <array>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/staging_directory.h"
#include "panicle3d/segmentation2d/segment.h"

namespace panicle3d::segmentation2d {

namespace fs = std::filesystem;

namespace {

const std::array<std::string, 6> kFeatures = {"hue", "saturation", "value", "red-share", "green-share", "blue-share"};

// Every feature of every pixel, quantised to 0..255: one CV_8UC1 plane per feature.
std::array<cv::Mat, 6> FeaturePlanes(const cv::Mat& bgr) {
  std::array<cv::Mat, 6> planes;
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV_FULL);  // hue over 0..255
  std::vector<cv::Mat> hsv_planes;
  cv::split(hsv, hsv_planes);
  planes[0] = hsv_planes[0];
  planes[1] = hsv_planes[1];
  planes[2] = hsv_planes[2];
  std::vector<cv::Mat> channels;
  cv::split(bgr, channels);
  cv::Mat sum;
  cv::add(channels[0], channels[1], sum, cv::noArray(), CV_32F);
  cv::add(sum, channels[2], sum, cv::noArray(), CV_32F);
  sum += 1.0f;  // black pixels have no chromaticity; avoid 0/0
  for (int c = 0; c < 3; ++c) {
    cv::Mat share;
    cv::divide(channels[2 - c], sum, share, 255.0, CV_32F);  // red, green, blue share
    share.convertTo(planes[3 + c], CV_8U);
  }
  return planes;
}

}  // namespace

ColourThreshold FitColourThreshold(const ColourThresholdFitOptions& options) {
  options.Check();
  // Histograms of each feature over panicle and non-panicle pixels.
  std::array<std::array<double, 256>, 6> panicle{}, other{};
  for (const fs::path& image_path : ListImages(options.images_dir)) {
    const std::string stem = image_path.stem().string();
    const cv::Mat image = ReadImage(image_path);
    const fs::path label_path = options.labels_dir / (stem + ".png");
    if (!fs::is_regular_file(label_path)) {
      ThrowInputError("{}: no label {} for this image; add the mask or remove the image", image_path.string(),
                      label_path.string());
    }
    const cv::Mat label = ReadMask(label_path, image.size());
    cv::Mat silhouette;
    if (!options.silhouettes_dir.empty())
      silhouette = ReadMask(options.silhouettes_dir / (stem + ".png"), image.size());
    const std::array<cv::Mat, 6> planes = FeaturePlanes(image);
    for (int y = 0; y < image.rows; ++y) {
      const unsigned char* l = label.ptr<unsigned char>(y);
      const unsigned char* s = silhouette.empty() ? nullptr : silhouette.ptr<unsigned char>(y);
      for (int x = 0; x < image.cols; ++x) {
        if (s && !s[x]) continue;
        for (int f = 0; f < 6; ++f) {
          const unsigned char v = planes[f].ptr<unsigned char>(y)[x];
          (l[x] ? panicle : other)[f][v] += 1;
        }
      }
    }
  }
  ColourThreshold best;
  best.fit_f_measure = -1;
  for (int f = 0; f < 6; ++f) {
    double total_panicle = 0;
    for (double c : panicle[f]) total_panicle += c;
    if (total_panicle == 0) ThrowInputError("{}: no panicle pixel in the labels", options.labels_dir.string());
    auto consider = [&](double tp, double fp, int t, bool above) {
      const double f_measure = tp > 0 ? 2 * tp / (2 * tp + fp + (total_panicle - tp)) : 0;
      if (f_measure > best.fit_f_measure) best = {kFeatures[f], t, above, f_measure};
    };
    // Panicle when feature < t: prefix sums.
    double tp = 0, fp = 0;
    for (int t = 1; t <= 255; ++t) {
      tp += panicle[f][t - 1];
      fp += other[f][t - 1];
      consider(tp, fp, t, false);
    }
    // Panicle when feature >= t: suffix sums.
    tp = fp = 0;
    for (int t = 255; t >= 1; --t) {
      tp += panicle[f][t];
      fp += other[f][t];
      consider(tp, fp, t, true);
    }
  }
  return best;
}

cv::Mat ApplyColourThreshold(const ColourThreshold& rule, const cv::Mat& bgr, const cv::Mat& silhouette) {
  int feature = -1;
  for (int f = 0; f < 6; ++f) {
    if (kFeatures[f] == rule.feature) feature = f;
  }
  if (feature < 0) ThrowInternalError("unknown colour feature '{}'", rule.feature);
  const cv::Mat plane = FeaturePlanes(bgr)[feature];
  cv::Mat mask;
  cv::compare(plane, rule.threshold, mask, rule.above ? cv::CMP_GE : cv::CMP_LT);
  if (!silhouette.empty()) mask &= silhouette;
  return mask;
}

int SegmentByColourThreshold(const ColourThreshold& rule, const SegmentOptions& options) {
  const std::vector<fs::path> images = ListImages(options.images_dir);
  OutputFolder out(options.out_dir, {options.images_dir, options.silhouettes_dir, options.background});
  cv::Size full_size;  // the first view's, which every view must have
  cv::Mat background;
  for (const fs::path& path : images) {
    const std::string stem = path.stem().string();
    const cv::Mat image = ReadImage(path);
    if (full_size.empty()) {
      full_size = image.size();
      background = ReadSegmentBackground(options, full_size);
    } else if (image.size() != full_size) {
      ThrowInputError("{}: view is not {}x{} like {}; all views of a plant must have one size", path.string(),
                      full_size.width, full_size.height, images.front().string());
    }
    WriteMask(out.Track(stem + ".png"),
              ApplyColourThreshold(rule, image, ViewSilhouette(path, options, full_size, background, nullptr, image)));
  }
  out.Commit();
  return static_cast<int>(images.size());
}

}  // namespace panicle3d::segmentation2d
