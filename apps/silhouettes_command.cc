// panicle3d silhouettes: parses options into SilhouettesOptions and prints a summary.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "panicle3d/silhouette/silhouettes_stage.h"

namespace panicle3d::cli {

namespace {

// Segmentation options shared by `silhouettes` and `reconstruct`.
void AddSegmentationOptions(CLI::App* cmd, silhouette::SilhouetteOptions* o, std::string* method) {
  cmd->add_option("--method", *method, "eq1 (default, paper eq. 1), hsv or background");
  cmd->add_option("--min-sum", o->min_sum, "eq1: b+g+r must exceed this (paper: 80)");
  cmd->add_option("--min-blob-px", o->min_blob_px, "drop silhouette blobs smaller than this (default 0: off)");
  cmd->add_option("--hsv-low-h", o->hsv_low_h, "hsv: lowest hue, OpenCV 0..180 (default 20)");
  cmd->add_option("--hsv-high-h", o->hsv_high_h, "hsv: highest hue (default 100)");
  cmd->add_option("--hsv-low-s", o->hsv_low_s, "hsv: lowest saturation 0..255 (default 40)");
  cmd->add_option("--hsv-high-s", o->hsv_high_s, "hsv: highest saturation (default 255)");
  cmd->add_option("--hsv-low-v", o->hsv_low_v, "hsv: lowest value 0..255 (default 40)");
  cmd->add_option("--hsv-high-v", o->hsv_high_v, "hsv: highest value (default 255)");
  cmd->add_option("--background-threshold", o->background_threshold,
                  "background: BGR distance to the empty booth above which a pixel is plant (default 40)");
  cmd->add_option("--cleanup-radius", o->cleanup_radius_px,
                  "background: radius of the morphological opening, px (default 1; 0 off)");
}

}  // namespace

void AddSilhouetteOptions(CLI::App* cmd, silhouette::SilhouetteOptions* options, std::string* method,
                          std::filesystem::path* background) {
  AddSegmentationOptions(cmd, options, method);
  cmd->add_option("--background", *background, "background: photo of the empty booth (same size as the images)");
}

void RegisterSilhouettes(CLI::App& app, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<silhouette::SilhouettesOptions>();
  auto method = std::make_shared<std::string>("eq1");
  CLI::App* cmd = app.add_subcommand("silhouettes", "plant silhouette masks of a folder of images (paper eq. 1)");
  cmd->add_option("--images", options->images_dir, "folder of images")->required();
  cmd->add_option("--out", options->out_dir, "folder for the masks <stem>.png (created)")->required();
  AddSilhouetteOptions(cmd, &options->segmentation, method.get(), &options->background);
  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      options->segmentation.method = silhouette::ParseSilhouetteMethod(*method);
      StderrProgress progress(flags.quiet);
      const silhouette::SilhouettesResult r = silhouette::ComputeSilhouettes(*options, progress.AsCallback());
      for (const auto& warning : r.warnings) spdlog::warn("{}", warning);
      std::uint64_t total = 0;
      for (const auto n : r.plant_pixels) total += n;
      fmt::print("silhouettes of {} images ({}) written to {}: {} plant pixels in all\n", r.images, *method,
                 options->out_dir.string(), total);
    };
  });
}

}  // namespace panicle3d::cli
