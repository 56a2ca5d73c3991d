// panicle3d evaluate 2d: compares predicted with truth masks, with the declared options of
// evaluation::Evaluate2dOptions; prints a table, optionally writes JSON.
// `evaluate` is a command group so that `evaluate 3d` can join it.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/evaluation/metrics2d.h"

namespace panicle3d::cli {

void RegisterEvaluate(CLI::App& app, const GlobalFlags& /*flags*/, Action* action) {
  CLI::App* group = app.add_subcommand("evaluate", "accuracy of results against ground truth");
  group->require_subcommand(1);
  auto options = std::make_shared<evaluation::Evaluate2dOptions>();
  CLI::App* cmd = group->add_subcommand("2d", "precision, recall, IoU and F of 2D masks, per image and mean");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);

  cmd->callback([=]() {
    *action = [=]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "evaluate 2d");
        const evaluation::Evaluate2dResult r = evaluation::Evaluate2d(*options);
        fmt::print("{:<28} {:>9} {:>9} {:>9} {:>9}\n", "image", "precision", "recall", "IoU", "F");
        for (const auto& image : r.images) {
          fmt::print("{:<28} {:9.4f} {:9.4f} {:9.4f} {:9.4f}\n", image.name, image.metrics.precision,
                     image.metrics.recall, image.metrics.iou, image.metrics.f_measure);
        }
        fmt::print("{:<28} {:9.4f} {:9.4f} {:9.4f} {:9.4f}\n", "mean", r.mean.precision, r.mean.recall, r.mean.iou,
                   r.mean.f_measure);
        if (!r.truth_without_prediction.empty()) {
          spdlog::warn("{} truth masks in {} have no prediction (first: {}); the mean covers the {} predicted views",
                       r.truth_without_prediction.size(), options->truth_dir.string(), r.truth_without_prediction[0],
                       r.images.size());
        }
      });
    };
  });
}

}  // namespace panicle3d::cli
