#include "panicle3d/segmentation2d/segment.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>

#include <tbb/task_group.h>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/options.h"
#include "panicle3d/core/staging_directory.h"
#include "panicle3d/segmentation2d/segment_steps.h"
#include "panicle3d/segmentation2d/segnet_model.h"
#include "panicle3d/segmentation2d/tiling.h"

namespace panicle3d::segmentation2d {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {
double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// One view decoded at the reduction, with its silhouette at full size (ViewSilhouette)
// and at the decoded size (that one reduced, else the colour rule's when tiles are skipped
// by colour, else empty).
struct DecodedView {
  cv::Mat image, silhouette, reduced_silhouette;
};
DecodedView DecodeView(const std::vector<fs::path>& images, std::size_t i, const SegmentOptions& options,
                       const cv::Size& full_size, int reduction, const cv::Mat& background,
                       CorruptImageLog* accept_corrupt) {
  DecodedView view;
  view.image = ReadImage(images[i], reduction, accept_corrupt);
  view.silhouette = ViewSilhouette(images[i], options, full_size, background, accept_corrupt,
                                   reduction == 1 ? view.image : cv::Mat());
  const bool same_size = view.image.size() == ReducedImageSize(full_size, reduction) &&
                         (view.silhouette.empty() || view.silhouette.size() == full_size);
  if (!same_size) {
    ThrowInputError("{}: view is not {}x{} like {}; all views of a plant must have one size", images[i].string(),
                    full_size.width, full_size.height, images.front().string());
  }
  if (!view.silhouette.empty()) {
    // A reduced pixel is plant if any of its full pixels is (INTER_AREA average > 0).
    cv::resize(view.silhouette, view.reduced_silhouette, view.image.size(), 0, 0, cv::INTER_AREA);
  } else if (options.skip_by_colour) {
    view.reduced_silhouette =
        silhouette::ComputeSilhouette(view.image, *options.skip_by_colour, cv::Mat(), images[i].string());
  }
  return view;
}

// The net's panicle probability over the decoded view (CV_8UC1), from the tiles holding
// plant pixels; counts the tiles in `result`.
cv::Mat InferPanicleProbability(const SegNetModel& model, const DecodedView& view, int batch_size,
                                SegmentResult* result) {
  const TileLayout layout = MakeTileLayout(view.image.size());
  const cv::Mat padded = PadToLayout(view.image, layout);
  const cv::Mat padded_silhouette =
      view.reduced_silhouette.empty() ? cv::Mat() : PadToLayout(view.reduced_silhouette, layout);
  const std::vector<int> wanted = TilesToInfer(layout, padded_silhouette);
  std::vector<cv::Mat> probability(layout.count());
  for (std::size_t b = 0; b < wanted.size(); b += batch_size) {
    std::vector<cv::Mat> batch;
    for (std::size_t k = b; k < std::min(wanted.size(), b + batch_size); ++k) {
      batch.push_back(CutTile(padded, layout, wanted[k]));
    }
    const std::vector<cv::Mat> predicted = model.PredictPanicleProbability(batch);
    for (std::size_t k = 0; k < predicted.size(); ++k) probability[wanted[b + k]] = predicted[k];
  }
  result->tiles_total += layout.count();
  result->tiles_inferred += static_cast<int>(wanted.size());
  cv::Mat spliced = SpliceTiles(probability, layout, CV_8UC1);
  // The net is trained on plant pixels only (train --silhouettes), so what it says off
  // the plant means nothing: without full-size silhouettes, the colour silhouette
  // decides, at the decoded scale (upscaling blurs its edge by at most one reduced pixel).
  if (view.silhouette.empty() && !view.reduced_silhouette.empty()) spliced.setTo(0, view.reduced_silhouette == 0);
  return spliced;
}

}  // namespace

cv::Mat ViewSilhouette(const fs::path& image, const SegmentOptions& options, const cv::Size& full_size,
                       const cv::Mat& background, CorruptImageLog* accept_corrupt, const cv::Mat& full_image) {
  if (!options.silhouettes_dir.empty()) {
    const fs::path path = options.silhouettes_dir / (image.stem().string() + ".png");
    if (!fs::is_regular_file(path)) {
      ThrowInputError("{}: no silhouette {} for this view; add it or drop `silhouettes`", image.string(),
                      path.string());
    }
    return ReadMask(path, full_size);
  }
  if (!options.compute_silhouettes) return {};
  // The net sees the view decoded at its reduction, the silhouette the full image, as in
  // `run`, whose silhouettes are computed at full size.
  return silhouette::ComputeSilhouette(full_image.empty() ? ReadImage(image, 1, accept_corrupt) : full_image,
                                       options.silhouette, background, image.string());
}

cv::Mat ReadSegmentBackground(const SegmentOptions& options, const cv::Size& full_size) {
  if (!options.silhouettes_dir.empty() || !options.compute_silhouettes ||
      options.silhouette.method != silhouette::SilhouetteMethod::kBackground) {
    return {};
  }
  cv::Mat background = ReadImage(options.background);
  if (background.size() != full_size) {
    ThrowOptionError("background",
                     "{}: the photo is {}x{}, the views {}x{}; give an empty-booth photo of the views' size",
                     options.background.string(), background.cols, background.rows, full_size.width, full_size.height);
  }
  return background;
}

int MatchingReduction(int image_width, int training_width) {
  if (training_width <= 0) return 1;
  int best = 1;
  double best_error = 1e300;
  for (int r : {1, 2, 4, 8}) {
    const double error = std::abs(std::log(double(image_width) / r / training_width));
    if (error < best_error - 1e-12) {
      best_error = error;
      best = r;
    }
  }
  return best;
}

std::vector<int> TilesToInfer(const TileLayout& layout, const cv::Mat& padded_silhouette) {
  std::vector<int> wanted;
  for (int t = 0; t < layout.count(); ++t) {
    if (padded_silhouette.empty() || cv::countNonZero(padded_silhouette(layout.TileRect(t))) > 0) wanted.push_back(t);
  }
  return wanted;
}

double ProbabilityCut(double threshold) { return std::floor(255.0 * threshold); }

cv::Mat PanicleMask(const cv::Mat& probability, const cv::Size& full_size, double cut, const cv::Mat& silhouette) {
  cv::Mat full = probability;
  if (full.size() != full_size) cv::resize(probability, full, full_size, 0, 0, cv::INTER_LINEAR);
  cv::Mat mask;
  cv::compare(full, cut, mask, cv::CMP_GT);
  if (!silhouette.empty()) mask &= silhouette;
  return mask;
}

SegmentResult Segment(const SegmentOptions& options, const ProgressCallback& progress) {
  options.Check();
  const auto start = Clock::now();
  SegNetModel::SetThreads(options.threads);
  const SegNetModel model = SegNetModel::Load(options.model_path);
  const std::vector<fs::path> images =
      options.image_paths.empty() ? ListImages(options.images_dir) : options.image_paths;
  OutputFolder out(options.out_dir,
                   {options.images_dir, options.silhouettes_dir, options.model_path, options.background});
  SegmentResult result;
  // Views of a plant share one size (docs/formats.md#image-sequences): the first view
  // gives the full size and, when automatic, the reduction that matches the model's
  // training scale.
  CorruptImageLog corrupt;
  CorruptImageLog* accept_corrupt = options.allow_corrupt_images ? &corrupt : nullptr;
  const cv::Size full_size = ReadImage(images.front(), 1, accept_corrupt).size();
  const int reduction = options.reduction != 0 ? options.reduction
                                               : MatchingReduction(full_size.width, model.training_image_size().width);
  result.reduction = reduction;
  const cv::Mat background = ReadSegmentBackground(options, full_size);
  if (options.keep_masks) result.masks.resize(images.size());
  const double cut = ProbabilityCut(options.panicle_threshold);
  // Declared before the writers, whose tasks add to it: on an exception ~task_group waits
  // for them, and that must happen while the counter still exists.
  std::atomic<std::int64_t> write_microseconds{0};
  tbb::task_group writers;
  for (std::size_t i = 0; i < images.size(); ++i) {
    auto phase = Clock::now();
    const DecodedView view = DecodeView(images, i, options, full_size, reduction, background, accept_corrupt);
    result.seconds_decode += SecondsSince(phase);
    phase = Clock::now();
    const cv::Mat spliced = InferPanicleProbability(model, view, options.batch_size, &result);
    result.seconds_infer += SecondsSince(phase);

    // Scaling to the full size and the PNG encoding, costly at 6000x4000, overlap with
    // the next view's inference.
    const std::string stem = images[i].stem().string();
    const fs::path out_path = out.Track(stem + ".png");
    cv::Mat* kept = options.keep_masks ? &result.masks[i].second : nullptr;
    if (kept) result.masks[i].first = stem;
    const cv::Mat silhouette = view.silhouette;
    writers.run([spliced, silhouette, full_size, out_path, cut, kept, &write_microseconds]() {
      const auto begin = Clock::now();
      const cv::Mat mask = PanicleMask(spliced, full_size, cut, silhouette);
      WriteMask(out_path, mask);
      if (kept) *kept = mask;  // 0/255 as written (each task owns its element)
      write_microseconds += std::int64_t(1e6 * SecondsSince(begin));
    });
    ++result.images;
    ReportProgress(progress, "segment", i + 1, images.size());
  }
  writers.wait();  // rethrows a failed write
  result.seconds_write = 1e-6 * double(write_microseconds);
  out.Commit();
  result.warnings = corrupt.Lines();
  result.seconds_total = SecondsSince(start);
  return result;
}

}  // namespace panicle3d::segmentation2d
