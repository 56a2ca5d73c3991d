#include "panicle3d/report/view_strip.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/report/html.h"

namespace panicle3d::report {
namespace {

// The photo at the coarsest of 1/8, 1/4, 1/2 and full size that is at least `width` wide
// (libjpeg's DCT scaling makes the coarse decodes cheap), then resized to `width`.
cv::Mat ReadSmall(const std::filesystem::path& path, int width) {
  cv::Mat image;
  for (const int reduction : {8, 4, 2, 1}) {
    image = ReadImage(path, reduction);
    if (image.cols >= width) break;
  }
  if (image.cols <= width) return image;
  cv::Mat small;
  const int height = std::max(1, int(std::lround(double(image.rows) * width / image.cols)));
  cv::resize(image, small, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return small;
}

cv::Mat SmallMask(const std::filesystem::path& path, cv::Size size) {
  cv::Mat small;
  cv::resize(ReadMask(path), small, size, 0, 0, cv::INTER_AREA);
  return small >= 128;
}

// The panicle mask tinted magenta, the silhouette's outline drawn in cyan.
void Overlay(const StripView& view, cv::Mat* image, std::string* note) {
  const auto layer = [&](const std::filesystem::path& path, const char* what, auto draw) {
    if (path.empty()) return;
    try {
      draw(SmallMask(path, image->size()));
    } catch (const std::exception& e) {
      *note += fmt::format("{}{} not shown: {}", note->empty() ? "" : "; ", what, e.what());
    }
  };
  layer(view.panicle_mask, "panicle mask", [&](const cv::Mat& mask) {
    cv::Mat tinted;
    cv::addWeighted(*image, 0.45, cv::Mat(image->size(), CV_8UC3, cv::Scalar(255, 0, 255)), 0.55, 0, tinted);
    tinted.copyTo(*image, mask);
  });
  layer(view.silhouette, "silhouette", [&](const cv::Mat& mask) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
    // Half-transparent, so that thin leaves inside the outline keep their colour.
    cv::Mat outlined = image->clone();
    cv::drawContours(outlined, contours, -1, cv::Scalar(255, 255, 0), 1, cv::LINE_AA);
    cv::addWeighted(outlined, 0.6, *image, 0.4, 0, *image);
  });
}

}  // namespace

std::vector<StripImage> RenderStrip(const std::vector<StripView>& views, const ReportOptions& options) {
  std::vector<StripImage> strip(views.size());
  tbb::parallel_for(std::size_t(0), views.size(), [&](std::size_t i) {
    StripImage& out = strip[i];
    out.name = views[i].name;
    cv::Mat image;
    try {
      image = ReadSmall(views[i].image, options.view_width);
    } catch (const std::exception& e) {  // InputError, or OpenCV's own on a degenerate image
      out.note = fmt::format("view not shown: {}", e.what());
      return;
    }
    Overlay(views[i], &image, &out.note);
    const std::vector<unsigned char> jpeg = EncodeImage("view.jpg", image, options.jpeg_quality);
    out.jpeg_base64 = Base64(jpeg.data(), jpeg.size());
    out.width = image.cols;
    out.height = image.rows;
  });
  return strip;
}

}  // namespace panicle3d::report
