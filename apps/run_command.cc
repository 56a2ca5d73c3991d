// panicle3d run: the whole method for one plant (see pipeline/run.h).
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/evaluation/metrics3d.h"
#include "panicle3d/pipeline/run.h"

namespace panicle3d::cli {

void RegisterRun(CLI::App& app, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<pipeline::RunOptions>();
  auto method = std::make_shared<std::string>("eq1");
  auto memory_gb = std::make_shared<double>(0.0);
  auto truth = std::make_shared<std::filesystem::path>();
  CLI::App* cmd = app.add_subcommand("run", "the whole method for one plant: SRM, SSRM, PM, SPM and report.json");
  AddReconstructOptions(cmd, &options->reconstruct, method.get(), memory_gb.get());
  cmd->add_option("--model", options->model_path, "SegNet model for the 2D panicle masks (e.g. models/segnet-lite.pt)");
  cmd->add_option("--panicle-masks", options->panicle_masks_dir, "ready-made 2D panicle masks <stem>.png instead");
  cmd->add_option("--panicle-threshold", options->panicle_threshold,
                  "with --model: panicle probability above which a pixel votes panicle (default 0.5, the arg-max)");
  CLI::Option* panicle_views =
      cmd->add_option("--panicle-views", options->panicle_views, "N evenly spaced views vote (default: all)");
  cmd->add_option("--panicle-view-list", options->panicle_view_list, "voting views by file name")->delimiter(',');
  cmd->add_option("--seed-mm", options->segmentation.supervoxels.seed_resolution_mm,
                  "VCCS seed spacing in mm (default 6)");
  auto vccs = std::make_shared<std::string>("grid");
  cmd->add_option("--vccs", *vccs, "supervoxel implementation: grid (default, fast) or pcl (PCL's, the reference)")
      ->check(CLI::IsMember({"grid", "pcl"}));
  auto coarse_rule = std::make_shared<std::string>("majority");
  // Checked while parsing (not only when run starts), so that `batch`, which parses the
  // options it forwards, rejects a typo before the first plant; the margin by the same
  // ClassifyOptions::Check() the library applies.
  cmd->add_option("--coarse-rule", *coarse_rule,
                  "coarse step: majority (default: a supervoxel's pooled votes are mostly panicle) or mask-point "
                  "(the paper's: any voxel with score > 0)")
      ->check(CLI::IsMember({"majority", "mask-point"}));
  cmd->add_option("--majority-margin", options->segmentation.classify.majority_margin,
                  "majority rule: score sum > margin x votes, in (-1, 1) (default 0)")
      ->check(CLI::Validator(
          [](std::string& value) -> std::string {
            segmentation3d::ClassifyOptions classify;
            if (!CLI::detail::lexical_cast(value, classify.majority_margin)) {
              return value + " is not a number";
            }
            try {
              classify.Check();
            } catch (const InputError& e) {
              return e.what();
            }
            return "";
          },
          "(-1, 1)"));
  cmd->add_option("--min-directions", options->segmentation.classify.min_directions,
                  "internal rule: panicle neighbours in at least this many of +-x +-y +-z (default 3)");
  cmd->add_option("--internal-passes", options->segmentation.classify.internal_passes,
                  "internal rule passes, 0 = until stable (default 1, as the paper)");
  cmd->add_flag("--xyz", options->write_xyz, "also write SRM.xyz, SSRM.xyz, PM.xyz, SPM.xyz text lists");
  cmd->add_option("--truth", *truth, "truth voxels.ply (simulator): print the 3D IoU of PM");
  cmd->add_option("--out", options->out_dir, "output folder (created)")->required();
  cmd->add_flag("--overwrite", options->overwrite, "replace an existing output folder");

  cmd->callback([=, &flags]() {
    // 0 is the library's "all views"; typed on the command line it is a mistake (issue 6:
    // fewer than one voting view is an error), so only leaving the option out means all.
    if (panicle_views->count() > 0 && options->panicle_views == 0) {
      ThrowInputError("--panicle-views 0: give at least 1 voting view, or leave the option out to vote with all views");
    }
    *action = [=, &flags]() {
      options->reconstruct.segmentation.method = silhouette::ParseSilhouetteMethod(*method);
      options->segmentation.supervoxels.backend = segmentation3d::ParseSupervoxelBackend(*vccs);
      options->segmentation.classify.coarse_rule = segmentation3d::ParseCoarseRule(*coarse_rule);
      options->reconstruct.memory_budget_bytes = std::uint64_t(*memory_gb * double(1ull << 30));
      nlohmann::json parameters = ReconstructParameters(options->reconstruct, *method);
      parameters["model"] = options->model_path.string();
      parameters["panicle_masks"] = options->panicle_masks_dir.string();
      parameters["panicle_views"] = options->panicle_views;
      parameters["vccs"] = *vccs;
      parameters["seed_mm"] = options->segmentation.supervoxels.seed_resolution_mm;
      parameters["panicle_threshold"] = options->panicle_threshold;
      parameters["coarse_rule"] = *coarse_rule;
      parameters["majority_margin"] = options->segmentation.classify.majority_margin;
      parameters["min_directions"] = options->segmentation.classify.min_directions;
      parameters["internal_passes"] = options->segmentation.classify.internal_passes;
      StderrProgress progress(flags.quiet);
      evaluation::TruthVoxels truth_voxels;
      if (!truth->empty()) {
        truth_voxels = evaluation::ReadTruthVoxels(*truth, options->reconstruct.sfs.grid);
        options->other_inputs.push_back(*truth);
      }
      const pipeline::RunResult r = pipeline::RunPipeline(*options, "run", parameters, progress.AsCallback());
      for (const auto& warning : r.warnings) spdlog::warn("{}", warning);
      const std::string out = options->out_dir.string();
      fmt::print("{} views ({} voting) -> {}\n", r.views, r.voting_views, out);
      fmt::print("  SRM  {:>9} voxels  {}/SRM.ply\n  SSRM {:>9} voxels  {}/SSRM.ply\n", r.srm, out, r.ssrm, out);
      fmt::print("  PM   {:>9} voxels  {}/PM.ply\n  SPM  {:>9} voxels  {}/SPM.ply\n", r.pm, out, r.spm, out);
      fmt::print("  report            {}/report.json\n", out);
      for (const auto& s : r.stages) fmt::print("  {:<12} {:7.2f} s\n", s.name, s.seconds);
      if (!truth->empty()) {
        const auto m =
            evaluation::EvaluatePanicleFiles(options->out_dir / "SRM.ply", options->out_dir / "PM.ply", truth_voxels);
        fmt::print("  3D IoU {:.3f} (precision {:.3f}, recall {:.3f}) against {}\n", m.iou, m.precision, m.recall,
                   truth->string());
      }
    };
  });
}

void RegisterEvaluate3d(CLI::App& app, const GlobalFlags& /*flags*/, Action* action) {
  CLI::App* group = app.get_subcommand("evaluate");
  auto srm = std::make_shared<std::filesystem::path>();
  auto pm = std::make_shared<std::filesystem::path>();
  auto truth = std::make_shared<std::filesystem::path>();
  auto json = std::make_shared<std::filesystem::path>();
  auto grid = std::make_shared<VoxelGrid>();
  CLI::App* cmd = group->add_subcommand("3d", "3D panicle IoU = TP/(TP+FP+FN) over the SRM's voxels");
  cmd->add_option("--srm", *srm, "SRM.ply")->required();
  cmd->add_option("--pred", *pm, "predicted panicle model, PM.ply")->required();
  cmd->add_option("--truth", *truth, "truth voxels.ply with uchar label (0 plant, 1 panicle)")->required();
  cmd->add_option("--json", *json, "also write the metrics as JSON");
  AddGridOptions(cmd, grid.get());
  cmd->callback([=]() {
    *action = [=]() {
      if (!json->empty()) CheckWritableFile(*json);
      const evaluation::Metrics3d m = evaluation::EvaluatePanicleFiles(*srm, *pm, *truth, *grid);
      fmt::print("SRM voxels {}  (labels transferred from the nearest truth voxel: {})\n", m.srm_voxels,
                 m.labels_transferred);
      fmt::print("TP {}  FP {}  FN {}  TN {}\n", m.tp, m.fp, m.fn, m.tn);
      fmt::print("IoU {:.4f}  precision {:.4f}  recall {:.4f}  F {:.4f}\n", m.iou, m.precision, m.recall, m.f_measure);
      if (!json->empty()) {
        const nlohmann::json j = {{"srm_voxels", m.srm_voxels}, {"tp", m.tp}, {"fp", m.fp}, {"fn", m.fn},
                                  {"tn", m.tn}, {"labels_transferred", m.labels_transferred}, {"iou", m.iou},
                                  {"precision", m.precision}, {"recall", m.recall}, {"f_measure", m.f_measure}};
        WriteBytesAtomically(*json, JsonText(j));
      }
    };
  });
}

}  // namespace panicle3d::cli
