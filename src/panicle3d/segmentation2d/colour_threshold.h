#pragma once
// The colour-only baseline the SegNet must beat: the single best threshold on one
// per-pixel colour feature (hue, saturation, value, or a chromaticity r, g, b share),
// fitted on labelled images to maximise the pooled panicle F-measure.
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::segmentation2d {

struct SegmentOptions;

struct ColourThreshold {
  std::string feature;       // "hue", "saturation", "value", "red-share", "green-share", "blue-share"
  int threshold = 0;         // on the feature quantised to 0..255
  bool above = true;         // panicle when feature >= threshold (else when feature < threshold)
  double fit_f_measure = 0;  // pooled F on the fitting images
};

struct ColourThresholdFitOptions {
  std::filesystem::path images_dir;       // required
  std::filesystem::path labels_dir;       // required: <stem>.png panicle masks
  std::filesystem::path silhouettes_dir;  // optional: only plant pixels are counted and classified

  // As `segment` names them: fit_images, fit_labels, fit_silhouettes.
  void Declare(OptionSet& set);
  void Check() const;
};

ColourThreshold FitColourThreshold(const ColourThresholdFitOptions& options);

// CV_8UC1 0/255 mask of `bgr` (CV_8UC3); restricted to `silhouette` when it is not empty.
cv::Mat ApplyColourThreshold(const ColourThreshold& rule, const cv::Mat& bgr, const cv::Mat& silhouette = {});

// Writes <out_dir>/<stem>.png for every image of options.images_dir, kept inside each
// view's silhouette as Segment keeps its masks (ViewSilhouette). Returns the number of
// masks written.
int SegmentByColourThreshold(const ColourThreshold& rule, const SegmentOptions& options);

}  // namespace panicle3d::segmentation2d
