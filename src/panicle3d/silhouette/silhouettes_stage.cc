#include "panicle3d/silhouette/silhouettes_stage.h"

#include <atomic>

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <opencv2/core.hpp>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/options.h"
#include "panicle3d/core/staging_directory.h"

namespace panicle3d::silhouette {

void SilhouettesOptions::Declare(OptionSet& set) {
  set.Path("images", &images_dir, PathRole::kInputFolder, "folder of images");
  set.Path("out", &out_dir, PathRole::kOutput, "folder for the masks <stem>.png (created)").NoEffectOnOutput();
  segmentation.Declare(set);
  set.Path("background", &background, PathRole::kInputFile,
           "background: photo of the empty booth (same size as the images)");
  set.Flag("allow_corrupt_images", &allow_corrupt_images,
           "use images whose JPEG data is corrupt, with a warning, instead of refusing them");
}

void SilhouettesOptions::Check() const {
  if (images_dir.empty()) ThrowOptionError("images", "give the folder of turntable images");
  if (out_dir.empty()) ThrowOptionError("out", "give the folder for the masks");
  if (segmentation.method == SilhouetteMethod::kBackground && background.empty()) {
    ThrowOptionError("background", "`method` background needs a photo of the empty booth");
  }
  segmentation.Check();
}

SilhouettesResult ComputeSilhouettes(const SilhouettesOptions& options, const ProgressCallback& progress) {
  options.Check();
  const std::vector<std::filesystem::path> images = ListImages(options.images_dir);
  OutputFolder out(options.out_dir, {options.images_dir, options.background});
  cv::Mat background;
  if (options.segmentation.method == SilhouetteMethod::kBackground) background = ReadImage(options.background);

  SilhouettesResult result;
  result.images = int(images.size());
  result.plant_pixels.assign(images.size(), 0);
  std::atomic<std::size_t> done{0};
  CorruptImageLog corrupt;
  tbb::parallel_for(std::size_t(0), images.size(), [&](std::size_t i) {
    const cv::Mat bgr = ReadImage(images[i], 1, options.allow_corrupt_images ? &corrupt : nullptr);
    const cv::Mat mask = ComputeSilhouette(bgr, options.segmentation, background, images[i].string());
    result.plant_pixels[i] = std::uint64_t(cv::countNonZero(mask));
    WriteMask(out.Track(images[i].stem().string() + ".png"), mask);
    ReportProgress(progress, "silhouettes", ++done, images.size());
  });
  out.Commit();
  result.warnings = corrupt.Lines();
  for (std::size_t i = 0; i < images.size(); ++i) {
    if (result.plant_pixels[i] == 0) {
      result.warnings.push_back(
          fmt::format("{}: no plant pixel (check `method` and its thresholds)", images[i].filename().string()));
    }
  }
  return result;
}

}  // namespace panicle3d::silhouette
