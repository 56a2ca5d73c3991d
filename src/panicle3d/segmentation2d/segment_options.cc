// The declared options of `segment` (core/options.h) and their checks.
#include <system_error>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"
#include "panicle3d/segmentation2d/segment.h"

namespace panicle3d::segmentation2d {

namespace fs = std::filesystem;

void SegmentOptions::Declare(OptionSet& set) {
  set.Path("model", &model_path, PathRole::kInputFile, "model file written by panicle3d train");
  set.Path("images", &images_dir, PathRole::kInputFolder, "folder of views");
  set.Path("out", &out_dir, PathRole::kOutput, "folder for <stem>.png panicle masks (created)").NoEffectOnOutput();
  set.Path("silhouettes", &silhouettes_dir, PathRole::kInputFolder,
           "folder of <stem>.png silhouettes: skip background tiles, keep panicles inside the plant "
           "(default: computed from each view with the silhouette options, as `run` does)");
  set.NegatedFlag("no_silhouettes", &compute_silhouettes,
                  "without `silhouettes`: keep the net's raw output everywhere, booth included");
  silhouette.Declare(set);
  set.Path("background", &background, PathRole::kInputFile,
           "background: photo of the empty booth (same size as the images)");
  set.Number("panicle_threshold", &panicle_threshold, "panicle probability above which a pixel is panicle")
      .Min(0, true)
      .Max(1, true);
  set.Int("batch", &batch_size, "tiles per forward pass").Range(1, 1024);
  set.Int("reduction", &reduction, "decode views at 1/N (1, 2, 4, 8); 0: the model's training scale").Range(0, 8);
  set.Int("threads", &threads, "torch CPU threads (0: one per core)").Range(0, 1024);
  set.Flag("allow_corrupt_images", &allow_corrupt_images,
           "use views whose JPEG data is corrupt, with a warning, instead of refusing them");
}

void SegmentOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (model_path.empty()) ThrowOptionError("model", "give the model file written by panicle3d train");
  if (images_dir.empty() && image_paths.empty()) ThrowOptionError("images", "give the folder of views");
  if (out_dir.empty()) ThrowOptionError("out", "give the folder for the panicle masks");
  if (reduction != 0 && reduction != 1 && reduction != 2 && reduction != 4 && reduction != 8) {
    ThrowOptionError("reduction", "{} is invalid; give 1, 2, 4 or 8 (or 0 for the model's training scale)", reduction);
  }
  CheckSilhouettes();
  if (skip_by_colour && skip_by_colour->method == silhouette::SilhouetteMethod::kBackground) {
    ThrowInternalError("segment: tile skipping by colour cannot use the background method");
  }
}

void SegmentOptions::CheckSilhouettes() const {
  silhouette.Check();
  std::error_code ec;
  if (!silhouettes_dir.empty() && !fs::is_directory(silhouettes_dir, ec)) {
    ThrowOptionError("silhouettes", "{}: folder not found; give the folder of <stem>.png silhouettes",
                     silhouettes_dir.string());
  }
  if (silhouettes_dir.empty() && compute_silhouettes &&
      silhouette.method == silhouette::SilhouetteMethod::kBackground && background.empty()) {
    ThrowOptionError("background", "`method` background needs a photo of the empty booth");
  }
}

void ColourThresholdFitOptions::Declare(OptionSet& set) {
  set.Path("fit_images", &images_dir, PathRole::kInputFolder, "with `colour_baseline`: labelled images to fit on");
  set.Path("fit_labels", &labels_dir, PathRole::kInputFolder, "with `colour_baseline`: their panicle masks");
  set.Path("fit_silhouettes", &silhouettes_dir, PathRole::kInputFolder,
           "with `colour_baseline`: their silhouettes (fit on plant pixels only)");
}

void ColourThresholdFitOptions::Check() const {
  if (images_dir.empty()) ThrowOptionError("fit_images", "give the folder of labelled images to fit the threshold on");
  if (labels_dir.empty()) ThrowOptionError("fit_labels", "give the folder of their panicle masks");
}

void SegmentCommandOptions::Declare(OptionSet& set) {
  segment.Declare(set);
  set.Flag("colour_baseline", &colour_baseline,
           "instead of a model, use the best single colour threshold fitted on `fit_images`/`fit_labels`");
  fit.Declare(set);
}

void SegmentCommandOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (segment.images_dir.empty()) ThrowOptionError("images", "give the folder of views");
  if (segment.out_dir.empty()) ThrowOptionError("out", "give the folder for the panicle masks");
  if (colour_baseline) {
    fit.Check();
    segment.CheckSilhouettes();
    return;
  }
  if (segment.model_path.empty()) ThrowOptionError("model", "give the model file (or use `colour_baseline`)");
  segment.Check();
}

}  // namespace panicle3d::segmentation2d
