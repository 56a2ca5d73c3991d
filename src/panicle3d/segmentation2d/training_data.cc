#include "panicle3d/segmentation2d/training_data.h"

#include <algorithm>
#include <random>
#include <system_error>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/options.h"
#include "panicle3d/segmentation2d/tiling.h"

namespace panicle3d::segmentation2d {

namespace fs = std::filesystem;

// Named as `train` declares them (TrainOptions::Declare).
void TrainingSetOptions::Check() const {
  if (images_dir.empty()) ThrowOptionError("images", "give the folder of training images");
  if (labels_dir.empty()) ThrowOptionError("labels", "give the folder of panicle label masks");
  if (!(background_tile_fraction >= 0.0 && background_tile_fraction <= 1.0)) {
    ThrowOptionError("background_tiles", "{} is out of range; give a share in [0, 1]", background_tile_fraction);
  }
  if (image_width < 0 || image_width > 65536) {
    ThrowOptionError("image_width", "{} is out of range; give 0 (images as they are) or a width in pixels",
                     image_width);
  }
}

namespace {

struct LabelledImage {
  cv::Mat image, label, silhouette;  // label 0/1, silhouette 0/255 or empty
};

fs::path CompanionMask(const fs::path& dir, const fs::path& image, const char* what, const char* fix) {
  const fs::path path = dir / (image.stem().string() + ".png");
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    ThrowInputError("{}: no {} {} for this image; {}", image.string(), what, path.string(), fix);
  }
  return path;
}

// The image at its own size with its label and silhouette (which must match it).
LabelledImage ReadAsIs(const TrainingSetOptions& options, const fs::path& image_path) {
  LabelledImage out;
  const fs::path label_path =
      CompanionMask(options.labels_dir, image_path, "label", "add the mask or remove the image");
  out.image = ReadImage(image_path);
  out.label = ReadMask(label_path, out.image.size());  // names the file and any bad value
  if (!options.silhouettes_dir.empty()) {
    out.silhouette =
        ReadMask(CompanionMask(options.silhouettes_dir, image_path, "silhouette", "add the mask or drop `silhouettes`"),
                 out.image.size());
  }
  return out;
}

// The image decoded options.image_width wide; the full-size label gives the view's size.
LabelledImage ReadReduced(const TrainingSetOptions& options, const fs::path& image_path) {
  LabelledImage out;
  const fs::path label_path =
      CompanionMask(options.labels_dir, image_path, "label", "add the mask or remove the image");
  const cv::Mat full_label = ReadMask(label_path);
  int reduction = 0;
  for (int r : {1, 2, 4, 8}) {
    if (ReducedImageSize(full_label.size(), r).width == options.image_width) reduction = r;
  }
  if (reduction == 0) {
    ThrowInputError("{}: a {}x{} view cannot be decoded {} px wide (only at 1/1, 1/2, 1/4 or 1/8); drop the "
                    "image or choose another `image_width`",
                    image_path.string(), full_label.cols, full_label.rows, options.image_width);
  }
  out.image = ReadImage(image_path, reduction);
  const cv::Size reduced = ReducedImageSize(full_label.size(), reduction);
  if (out.image.size() != reduced) {
    ThrowInputError("{}: image decodes to {}x{} at 1/{} but its label {} is {}x{} (expected {}x{} at full size); "
                    "labels must have the image's size",
                    image_path.string(), out.image.cols, out.image.rows, reduction, label_path.string(),
                    full_label.cols, full_label.rows, reduced.width * reduction, reduced.height * reduction);
  }
  // INTER_AREA averages each reduced pixel's full pixels: >= 128 is a majority, > 0 any.
  cv::resize(full_label, out.label, reduced, 0, 0, cv::INTER_AREA);
  out.label = out.label >= 128;
  if (!options.silhouettes_dir.empty()) {
    const cv::Mat full_silhouette =
        ReadMask(CompanionMask(options.silhouettes_dir, image_path, "silhouette", "add the mask or drop `silhouettes`"),
                 full_label.size());
    cv::resize(full_silhouette, out.silhouette, reduced, 0, 0, cv::INTER_AREA);
    out.silhouette = out.silhouette > 0;
  }
  return out;
}

}  // namespace

TrainingSet LoadTrainingSet(const TrainingSetOptions& options, const ProgressCallback& progress) {
  options.Check();
  const std::vector<fs::path> images = ListImages(options.images_dir);
  std::error_code ec;
  if (!fs::is_directory(options.labels_dir, ec)) {
    ThrowInputError("{}: label folder not found; give `labels` with one <stem>.png mask per image",
                    options.labels_dir.string());
  }
  if (!options.silhouettes_dir.empty() && !fs::is_directory(options.silhouettes_dir, ec)) {
    ThrowInputError("{}: silhouette folder not found; give `silhouettes` with one <stem>.png mask per image",
                    options.silhouettes_dir.string());
  }
  TrainingSet set;
  std::mt19937_64 random(options.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (std::size_t i = 0; i < images.size(); ++i) {
    LabelledImage read = options.image_width == 0 ? ReadAsIs(options, images[i]) : ReadReduced(options, images[i]);
    const cv::Mat& image = read.image;
    if (set.image_size.empty()) set.image_size = image.size();
    if (image.size() != set.image_size) {
      ThrowInputError("{}: image is {}x{} but {} is {}x{}; train on images of one size (one pixel scale) or give "
                      "`image_width`",
                      images[i].string(), image.cols, image.rows, set.image_names.front(), set.image_size.width,
                      set.image_size.height);
    }
    cv::Mat label;
    cv::threshold(read.label, label, 0, 1, cv::THRESH_BINARY);
    const cv::Mat& silhouette = read.silhouette;
    const TileLayout layout = MakeTileLayout(image.size());
    const cv::Mat padded_image = PadToLayout(image, layout), padded_label = PadToLayout(label, layout);
    const cv::Mat padded_silhouette = silhouette.empty() ? cv::Mat() : PadToLayout(silhouette, layout);
    set.image_names.push_back(images[i].filename().string());
    for (int t = 0; t < layout.count(); ++t) {
      LabelledTile tile{CutTile(padded_image, layout, t), CutTile(padded_label, layout, t),
                        padded_silhouette.empty() ? cv::Mat() : CutTile(padded_silhouette, layout, t),
                        static_cast<int>(set.image_names.size()) - 1};
      // Draw for every tile so the choice of one tile does not depend on the others' content.
      const bool keep_background = uniform(random) < options.background_tile_fraction;
      const LossPixelCounts counts = CountLossPixels(tile);
      if (counts.counted == 0) continue;  // no plant pixel: the loss would have nothing to count
      if (counts.panicle == 0 && !keep_background) continue;
      set.panicle_pixels += static_cast<std::uint64_t>(counts.panicle);
      set.pixels += static_cast<std::uint64_t>(counts.counted);
      set.tiles.push_back(std::move(tile));
    }
    ReportProgress(progress, "load training set", i + 1, images.size());
  }
  if (set.tiles.empty()) {
    ThrowInputError("{}: no training tiles (no panicle pixel and no background tile kept); check the labels",
                    options.labels_dir.string());
  }
  return set;
}

LossPixelCounts CountLossPixels(const LabelledTile& tile) {
  if (tile.loss_mask.empty()) return {static_cast<std::int64_t>(tile.label.total()), cv::countNonZero(tile.label)};
  cv::Mat counted_label;
  cv::bitwise_and(tile.label, tile.loss_mask, counted_label);
  return {cv::countNonZero(tile.loss_mask), cv::countNonZero(counted_label)};
}

LabelledTile AugmentTile(const LabelledTile& tile, std::mt19937_64& random) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const bool flip = unit(random) < 0.5;
  // Brightness and white-balance jitter: the net must not rely on exact colours.
  const double brightness = 0.85 + 0.3 * unit(random);
  cv::Scalar gain;
  for (int c = 0; c < 3; ++c) gain[c] = brightness * (0.94 + 0.12 * unit(random));
  LabelledTile out;
  out.source_image = tile.source_image;
  cv::multiply(tile.image, gain, out.image, 1.0, CV_8UC3);
  if (flip) {
    // Into fresh Mats: cv::flip into a Mat header that shares the tile's buffer would
    // mirror the stored label in place, and every later epoch would train on a label
    // mirrored against its image.
    cv::flip(out.image, out.image, 1);
    cv::flip(tile.label, out.label, 1);
    if (!tile.loss_mask.empty()) cv::flip(tile.loss_mask, out.loss_mask, 1);
  } else {
    out.label = tile.label;
    out.loss_mask = tile.loss_mask;
  }
  return out;
}

std::vector<const LabelledTile*> TilesOfImages(const TrainingSet& set, const std::vector<int>& image_indices) {
  std::vector<const LabelledTile*> tiles;
  for (const LabelledTile& tile : set.tiles) {
    if (std::find(image_indices.begin(), image_indices.end(), tile.source_image) != image_indices.end()) {
      tiles.push_back(&tile);
    }
  }
  return tiles;
}

}  // namespace panicle3d::segmentation2d
