// panicle3d segment: parses options into SegmentOptions and prints a summary.
#include <fmt/format.h>

#include "cli_common.h"
#include "panicle3d/core/error.h"
#include "panicle3d/segmentation2d/colour_threshold.h"
#include "panicle3d/segmentation2d/segment.h"

namespace panicle3d::cli {

void RegisterSegment(CLI::App& app, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<segmentation2d::SegmentOptions>();
  CLI::App* cmd = app.add_subcommand("segment", "2D panicle masks of every view with a trained SegNet");
  cmd->add_option("--model", options->model_path, "model file written by panicle3d train (required)");
  cmd->add_option("--images", options->images_dir, "folder of views")->required();
  cmd->add_option("--out", options->out_dir, "folder for <stem>.png panicle masks (created)")->required();
  cmd->add_option("--silhouettes", options->silhouettes_dir,
                  "folder of <stem>.png silhouettes: skip background tiles, keep panicles inside the plant");
  cmd->add_option("--panicle-threshold", options->panicle_threshold,
                  "panicle probability above which a pixel is panicle (default 0.5)");
  cmd->add_option("--batch", options->batch_size, "tiles per forward pass (default 8)");
  cmd->add_option("--reduction", options->reduction,
                  "decode views at 1/N (1, 2, 4, 8); default: the model's training scale");
  cmd->add_option("--threads", options->threads, "torch CPU threads (default: one per core)");
  auto fit = std::make_shared<segmentation2d::ColourThresholdFitOptions>();
  auto colour_baseline = std::make_shared<bool>(false);
  cmd->add_flag("--colour-baseline", *colour_baseline,
                "instead of a model, use the best single colour threshold fitted on --fit-images/--fit-labels");
  cmd->add_option("--fit-images", fit->images_dir, "with --colour-baseline: labelled images to fit on");
  cmd->add_option("--fit-labels", fit->labels_dir, "with --colour-baseline: their panicle masks");
  cmd->add_option("--fit-silhouettes", fit->silhouettes_dir,
                  "with --colour-baseline: their silhouettes (fit on plant pixels only)");

  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      if (*colour_baseline) {
        const segmentation2d::ColourThreshold rule = segmentation2d::FitColourThreshold(*fit);
        const int n = segmentation2d::SegmentByColourThreshold(rule, options->images_dir, options->silhouettes_dir,
                                                               options->out_dir);
        fmt::print("colour baseline: panicle where {} {} {} (fitted F {:.4f}); {} masks -> {}\n", rule.feature,
                   rule.above ? ">=" : "<", rule.threshold, rule.fit_f_measure, n, options->out_dir.string());
        return;
      }
      if (options->model_path.empty()) ThrowInputError("--model: give the model file (or use --colour-baseline)");
      StderrProgress progress(flags.quiet);
      const segmentation2d::SegmentResult r = segmentation2d::Segment(*options, progress.AsCallback());
      fmt::print("segmented {} views -> {} (decoded at 1/{})\n", r.images, options->out_dir.string(), r.reduction);
      fmt::print("  tiles      {} inferred, {} skipped as background\n", r.tiles_inferred,
                 r.tiles_total - r.tiles_inferred);
      fmt::print("  seconds    decode {:.2f}, infer {:.2f}, write {:.2f}, total {:.2f}\n", r.seconds_decode,
                 r.seconds_infer, r.seconds_write, r.seconds_total);
    };
  });
}

}  // namespace panicle3d::cli
