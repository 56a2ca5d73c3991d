// panicle3d simulate: parses options into SimulateOptions and prints a summary.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "panicle3d/simulation/simulator.h"

namespace panicle3d::cli {

void RegisterSimulate(CLI::App& app, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<simulation::SimulateOptions>();
  auto stage = std::make_shared<std::string>("flowering");
  CLI::App* cmd = app.add_subcommand("simulate", "render a synthetic potted rice plant on the turntable, with truth");
  cmd->add_option("--out", options->out_dir, "output folder (created)")->required();
  cmd->add_option("--seed", options->seed, "random seed: same seed, same bytes");
  cmd->add_option("--views", options->views, "number of turntable views (paper: 90)");
  cmd->add_option("--width", options->rig.width, "image width in pixels (paper: 6000)");
  cmd->add_option("--height", options->rig.height, "image height in pixels (paper: 4000)");
  cmd->add_option("--stage", *stage, "growth stage: flowering or mature");
  cmd->add_flag("--calibration", options->calibration, "also render chessboard sequences into calib/");
  cmd->add_option("--calibration-views", options->calibration_intrinsic_views,
                  "chessboard views for intrinsics (default 20)");
  cmd->add_option("--format", options->image_format, "image format: jpg or png");
  cmd->add_option("--jpeg-quality", options->jpeg_quality, "JPEG quality 1-100 (default 95)");
  cmd->add_option("--supersampling", options->render.supersampling, "samples per pixel side at edges (default 3)");
  cmd->add_option("--noise-sigma", options->render.noise_sigma, "sensor noise, 8-bit units (default 2)");
  cmd->add_option("--min-tillers", options->plant.min_tillers, "fewest tillers (default 10)");
  cmd->add_option("--max-tillers", options->plant.max_tillers, "most tillers (default 40)");
  cmd->add_flag("--overwrite", options->overwrite, "replace an existing output folder");
  auto no_truth_voxels = std::make_shared<bool>(false);
  cmd->add_flag("--no-truth-voxels", *no_truth_voxels, "skip truth/voxels.ply");
  AddGridOptions(cmd, &options->grid);

  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      options->stage = simulation::ParseGrowthStage(*stage);
      options->write_truth_voxels = !*no_truth_voxels;
      StderrProgress progress(flags.quiet);
      const simulation::SimulateResult r = simulation::Simulate(*options, progress.AsCallback());
      for (const auto& warning : r.warnings) spdlog::warn("{}", warning);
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
    };
  });
}

}  // namespace panicle3d::cli
