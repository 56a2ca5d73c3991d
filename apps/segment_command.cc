// panicle3d segment: panicle masks of a folder of views, with the declared options of
// segmentation2d::SegmentCommandOptions, and a summary.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/segmentation2d/colour_threshold.h"
#include "panicle3d/segmentation2d/segment.h"

namespace panicle3d::cli {

void RegisterSegment(CLI::App& app, const GlobalFlags& flags, Action* action) {
  namespace seg = segmentation2d;
  auto options = std::make_shared<seg::SegmentCommandOptions>();
  CLI::App* cmd = app.add_subcommand("segment", "2D panicle masks of every view with a trained SegNet");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);

  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "segment");
        options->Check();
        const seg::SegmentOptions& o = options->segment;
        if (options->colour_baseline) {
          const seg::ColourThreshold rule = seg::FitColourThreshold(options->fit);
          const int n = seg::SegmentByColourThreshold(rule, o);
          fmt::print("colour baseline: panicle where {} {} {} (fitted F {:.4f}); {} masks -> {}\n", rule.feature,
                     rule.above ? ">=" : "<", rule.threshold, rule.fit_f_measure, n, o.out_dir.string());
          return;
        }
        StderrProgress progress(flags.quiet);
        const seg::SegmentResult r = seg::Segment(o, progress.AsCallback());
        for (const auto& warning : r.warnings) spdlog::warn("{}", WithFlagNames(warning, set));
        fmt::print("segmented {} views -> {} (decoded at 1/{})\n", r.images, o.out_dir.string(), r.reduction);
        fmt::print("  tiles      {} inferred, {} skipped as background\n", r.tiles_inferred,
                   r.tiles_total - r.tiles_inferred);
        fmt::print("  seconds    decode {:.2f}, infer {:.2f}, write {:.2f}, total {:.2f}\n", r.seconds_decode,
                   r.seconds_infer, r.seconds_write, r.seconds_total);
      });
    };
  });
}

}  // namespace panicle3d::cli
