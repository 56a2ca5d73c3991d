#include "panicle3d/silhouette/silhouette.h"

#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"

namespace panicle3d::silhouette {

namespace {

const EnumNames<SilhouetteMethod>& MethodNames() {
  static const EnumNames<SilhouetteMethod> names{
      {SilhouetteMethod::kEq1, "eq1"}, {SilhouetteMethod::kHsv, "hsv"}, {SilhouetteMethod::kBackground, "background"}};
  return names;
}

}  // namespace

std::string ToString(SilhouetteMethod method) { return NameOf(MethodNames(), method); }

void SilhouetteOptions::Declare(OptionSet& set) {
  set.Enum("method", &method, MethodNames(),
           "plant/background segmentation: eq1 (paper eq. 1), hsv or background (empty-booth photo)");
  set.Int("min_sum", &min_sum, "eq1: b+g+r must exceed this (paper: 80)").Range(0, 765);
  set.Int("min_blob_px", &min_blob_px, "drop silhouette blobs smaller than this many pixels (0: off)").Min(0);
  set.Int("hsv_low_h", &hsv_low_h, "hsv: lowest hue, OpenCV 0..180").Range(0, 180);
  set.Int("hsv_high_h", &hsv_high_h, "hsv: highest hue").Range(0, 180);
  set.Int("hsv_low_s", &hsv_low_s, "hsv: lowest saturation").Range(0, 255);
  set.Int("hsv_high_s", &hsv_high_s, "hsv: highest saturation").Range(0, 255);
  set.Int("hsv_low_v", &hsv_low_v, "hsv: lowest value").Range(0, 255);
  set.Int("hsv_high_v", &hsv_high_v, "hsv: highest value").Range(0, 255);
  set.Number("background_threshold", &background_threshold,
             "background: BGR distance to the empty booth above which a pixel is plant")
      .Range(0, 442);
  set.Int("cleanup_radius", &cleanup_radius_px, "background: radius of the morphological opening, px (0: off)")
      .Range(0, 10);
}

void SilhouetteOptions::Check() const {
  CheckDeclaredRanges(*this);
  auto check_order = [](const char* channel, int low, int high) {
    if (low > high) {
      ThrowOptionError(fmt::format("hsv_low_{}", channel), "{} is above `hsv_high_{}` {}; give low <= high", low,
                       channel, high);
    }
  };
  check_order("h", hsv_low_h, hsv_high_h);
  check_order("s", hsv_low_s, hsv_high_s);
  check_order("v", hsv_low_v, hsv_high_v);
}

namespace {

cv::Mat Eq1Mask(const cv::Mat& bgr, int min_sum) {
  cv::Mat mask(bgr.size(), CV_8UC1);
  for (int y = 0; y < bgr.rows; ++y) {
    const std::uint8_t* in = bgr.ptr<std::uint8_t>(y);
    std::uint8_t* out = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      out[x] = IsPlantPixelEq1(in[3 * x], in[3 * x + 1], in[3 * x + 2], min_sum) ? 255 : 0;
    }
  }
  return mask;
}

cv::Mat HsvMask(const cv::Mat& bgr, const SilhouetteOptions& o) {
  cv::Mat hsv, mask;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(o.hsv_low_h, o.hsv_low_s, o.hsv_low_v),
              cv::Scalar(o.hsv_high_h, o.hsv_high_s, o.hsv_high_v), mask);
  return mask;
}

cv::Mat BackgroundMask(const cv::Mat& bgr, const cv::Mat& background, const SilhouetteOptions& o) {
  cv::Mat mask(bgr.size(), CV_8UC1);
  const double threshold2 = o.background_threshold * o.background_threshold;
  for (int y = 0; y < bgr.rows; ++y) {
    const std::uint8_t* a = bgr.ptr<std::uint8_t>(y);
    const std::uint8_t* b = background.ptr<std::uint8_t>(y);
    std::uint8_t* out = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      double d2 = 0;
      for (int c = 0; c < 3; ++c) {
        const double d = double(a[3 * x + c]) - double(b[3 * x + c]);
        d2 += d * d;
      }
      out[x] = d2 > threshold2 ? 255 : 0;
    }
  }
  if (o.cleanup_radius_px > 0) {
    const int size = 2 * o.cleanup_radius_px + 1;
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(size, size));
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN, kernel);
  }
  return mask;
}

}  // namespace

void RemoveSmallBlobs(cv::Mat* mask, int min_px) {
  if (min_px <= 1) return;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(*mask, labels, stats, centroids, 8, CV_32S);
  std::vector<std::uint8_t> keep(n, 0);
  for (int i = 1; i < n; ++i) keep[i] = stats.at<int>(i, cv::CC_STAT_AREA) >= min_px;
  for (int y = 0; y < mask->rows; ++y) {
    const int* l = labels.ptr<int>(y);
    std::uint8_t* m = mask->ptr<std::uint8_t>(y);
    for (int x = 0; x < mask->cols; ++x) m[x] = keep[l[x]] ? 255 : 0;
  }
}

cv::Mat ComputeSilhouette(const cv::Mat& bgr, const SilhouetteOptions& options, const cv::Mat& background,
                          const std::string& source) {
  if (bgr.empty() || bgr.type() != CV_8UC3) ThrowInputError("{}: expected an 8-bit colour image", source);
  cv::Mat mask;
  switch (options.method) {
    case SilhouetteMethod::kEq1: mask = Eq1Mask(bgr, options.min_sum); break;
    case SilhouetteMethod::kHsv: mask = HsvMask(bgr, options); break;
    case SilhouetteMethod::kBackground:
      if (background.empty()) ThrowOptionError("background", "the background method needs a photo of the empty booth");
      if (background.size() != bgr.size() || background.type() != CV_8UC3) {
        ThrowInputError("{}: is {}x{} but the background photo is {}x{}; give a background of the same size", source,
                        bgr.cols, bgr.rows, background.cols, background.rows);
      }
      mask = BackgroundMask(bgr, background, options);
      break;
  }
  RemoveSmallBlobs(&mask, options.min_blob_px);
  return mask;
}

}  // namespace panicle3d::silhouette
