// panicle3d evaluate 2d: compares predicted with truth masks, with the declared options of
// evaluation::Evaluate2dOptions; prints a table, optionally writes JSON.
// `evaluate` is a command group so that `evaluate 3d` can join it.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/evaluation/metrics2d.h"
#include "panicle3d/evaluation/traits_metrics.h"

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

void PrintTraitsEvaluation(const evaluation::TraitsEvaluation& e) {
  fmt::print("panicles: {} predicted, {} true (count error {:+d}); {} matched, mean instance IoU {:.3f}\n", e.predicted,
             e.truth, e.count_error, e.matches.size(), e.mean_iou);
  fmt::print("{:<18} {:>4} {:>10} {:>8} {:>8}\n", "trait", "n", "MAE", "rRMSE", "R2");
  for (const evaluation::TraitAgreement& a : e.traits) {
    fmt::print("{:<18} {:>4} {:>10.2f} {:>7.1f}% {:>8.3f}\n", a.trait, a.n, a.mae, 100 * a.rrmse, a.r2);
  }
  if (!e.unmatched_predicted.empty()) {
    fmt::print("unmatched predicted panicles: {}\n", fmt::join(e.unmatched_predicted, " "));
  }
  if (!e.unmatched_truth.empty()) fmt::print("unmatched true panicles: {}\n", fmt::join(e.unmatched_truth, " "));
}

void RegisterEvaluateTraits(CLI::App& app, const GlobalFlags& /*flags*/, Action* action) {
  CLI::App* group = app.get_subcommand("evaluate");
  auto options = std::make_shared<evaluation::EvaluateTraitsOptions>();
  CLI::App* cmd = group->add_subcommand(
      "traits", "per-panicle traits of a run against the simulator's truth: count, MAE, rRMSE, R2, instance IoU");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);
  cmd->callback([=]() {
    *action = [=]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "evaluate traits");
        PrintTraitsEvaluation(evaluation::EvaluateTraits(*options));
      });
    };
  });
}

}  // namespace panicle3d::cli
