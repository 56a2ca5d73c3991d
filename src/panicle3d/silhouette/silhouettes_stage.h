#pragma once
// `panicle3d silhouettes`: one mask per image of a folder, written as <stem>.png.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "panicle3d/core/progress.h"
#include "panicle3d/silhouette/silhouette.h"

namespace panicle3d::silhouette {

struct SilhouettesOptions {
  std::filesystem::path images_dir;  // --images: every image of the folder
  std::filesystem::path out_dir;     // --out: created if needed; masks <stem>.png
  std::filesystem::path background;  // --background: empty-booth photo (background method only)
  SilhouetteOptions segmentation;    // method and thresholds (default eq1, m = 80)
  // Images whose JPEG data libjpeg reports as corrupt are refused; true uses them as
  // decoded, with a warning each.
  bool allow_corrupt_images = false;

  void Declare(OptionSet& set);

  void Check() const;
};

struct SilhouettesResult {
  int images = 0;
  std::vector<std::uint64_t> plant_pixels;  // per image, in file-name order
  std::vector<std::string> warnings;        // e.g. an image with no plant pixel
};

// Processes the images in parallel; each mask is written atomically.
SilhouettesResult ComputeSilhouettes(const SilhouettesOptions& options, const ProgressCallback& progress = {});

}  // namespace panicle3d::silhouette
