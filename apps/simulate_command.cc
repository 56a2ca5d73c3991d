// panicle3d simulate: a synthetic data set with the declared options of
// simulation::SimulateOptions, and a summary.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/simulation/simulator.h"

namespace panicle3d::cli {

void RegisterSimulate(CLI::App& app, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<simulation::SimulateOptions>();
  CLI::App* cmd = app.add_subcommand("simulate", "render a synthetic potted rice plant on the turntable, with truth");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);

  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "simulate");
        StderrProgress progress(flags.quiet);
        const simulation::SimulateResult r = simulation::Simulate(*options, progress.AsCallback());
        for (const auto& warning : r.warnings) spdlog::warn("{}", WithFlagNames(warning, set));
        fmt::print("simulated {} ({}, seed {}): {} views of {}x{}\n", options->out_dir.string(),
                   simulation::ToString(options->stage), options->seed, r.views, r.rig.camera.width,
                   r.rig.camera.height);
        fmt::print("  plant      {} tillers, {} leaves, {} panicles, {} grains ({} primitives)\n", r.tillers, r.leaves,
                   r.panicles, r.grains, r.primitives);
        if (options->write_truth_voxels) {
          fmt::print("  truth      {} voxels of {} mm, {} panicle ({:.1f} %)\n", r.truth_voxels, options->grid.voxel_mm,
                     r.truth_panicle_voxels, r.truth_voxels ? 100.0 * r.truth_panicle_voxels / r.truth_voxels : 0.0);
        }
        fmt::print("  seconds    generate {:.2f}, render+write {:.2f}, truth voxels {:.2f}, calibration {:.2f}, "
                   "total {:.2f}\n",
                   r.seconds_generate, r.seconds_render, r.seconds_voxelize, r.seconds_calibration, r.seconds_total);
      });
    };
  });
}

}  // namespace panicle3d::cli
