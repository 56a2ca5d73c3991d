// panicle3d run: the whole method for one plant (see pipeline/run.h).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/core/error.h"
#include "panicle3d/evaluation/metrics3d.h"
#include "panicle3d/evaluation/traits_metrics.h"
#include "panicle3d/pipeline/run.h"

namespace panicle3d::cli {
namespace {

void PrintRunSummary(const pipeline::RunOptions& options, const pipeline::RunResult& r) {
  const std::string out = options.out_dir.string();
  fmt::print("{} views ({} voting) -> {}\n", r.views, r.voting_views, out);
  fmt::print("  SRM  {:>9} voxels  {}/SRM.ply\n  SSRM {:>9} voxels  {}/SSRM.ply\n", r.srm, out, r.ssrm, out);
  fmt::print("  PM   {:>9} voxels  {}/PM.ply\n  SPM  {:>9} voxels  {}/SPM.ply\n", r.pm, out, r.spm, out);
  fmt::print("  panicles {:>6}         {}/panicles.csv\n", r.panicles.size(), out);
  fmt::print("  report            {}/report.json\n", out);
  fmt::print("  report page       {}/report.html\n", out);
  for (const auto& s : r.stages) fmt::print("  {:<12} {:7.2f} s\n", s.name, s.seconds);
}

// With the simulator's per-panicle truth beside the truth voxels (its truth/ folder), how
// the panicles agree. The run's outputs are complete by now: a problem here is a warning.
void PrintPanicleAgreement(const std::filesystem::path& out, const std::filesystem::path& truth_voxels) {
  const std::filesystem::path truth_dir = std::filesystem::absolute(truth_voxels).parent_path();
  if (truth_voxels.filename() != "voxels.ply" || !std::filesystem::exists(truth_dir / "panicles.json")) return;
  evaluation::EvaluateTraitsOptions o;
  o.pred_dir = out;
  o.truth_dir = truth_dir;
  evaluation::TraitsEvaluation e;
  try {
    e = evaluation::EvaluateTraits(o);
  } catch (const InputError& error) {
    spdlog::warn("panicles not compared with the truth: {}", error.what());
    return;
  }
  fmt::print("  panicles {} found, {} true, {} matched (mean instance IoU {:.3f})", e.predicted, e.truth,
             e.matches.size(), e.mean_iou);
  if (!e.traits.empty()) fmt::print("; length rRMSE {:.1f} %", 100 * e.traits[0].rrmse);
  fmt::print(" (panicle3d evaluate traits)\n");
}

}  // namespace

pipeline::RunOptions ParseRunOptions(const std::vector<std::string>& arguments) {
  pipeline::RunOptions options;
  CLI::App app;
  const DeclaredFlags flags(&app, OptionSet::Declared(&options), true);
  std::vector<const char*> argv{"panicle3d-run"};
  for (const std::string& a : arguments) argv.push_back(a.c_str());
  try {
    app.parse(int(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    ThrowInputError("run option for every plant: {}", e.what());
  }
  ApplyFlags(flags, &options, "run");
  const OptionSet set = OptionSet::Declared(&options);
  WithFlagErrors(set, [&] { set.CheckRanges(); });
  return options;
}

void RegisterRun(CLI::App& app, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<pipeline::RunOptions>();
  auto truth = std::make_shared<std::filesystem::path>();
  CLI::App* cmd = app.add_subcommand("run", "the whole method for one plant: SRM, SSRM, PM, SPM and report.json");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), true);
  cmd->add_option("--truth", *truth, "truth voxels.ply (simulator): print the 3D IoU of PM");

  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "run");
        StderrProgress progress(flags.quiet);
        evaluation::TruthVoxels truth_voxels;
        if (!truth->empty()) {
          truth_voxels = evaluation::ReadTruthVoxels(*truth, options->reconstruct.sfs.grid);
          options->other_inputs.push_back(*truth);
        }
        const pipeline::RunResult r = pipeline::RunPipeline(*options, progress.AsCallback());
        for (const auto& warning : r.warnings) spdlog::warn("{}", WithFlagNames(warning, set));
        PrintRunSummary(*options, r);
        if (!truth->empty()) {
          const auto m =
              evaluation::EvaluatePanicleFiles(options->out_dir / "SRM.ply", options->out_dir / "PM.ply", truth_voxels);
          fmt::print("  3D IoU {:.3f} (precision {:.3f}, recall {:.3f}) against {}\n", m.iou, m.precision, m.recall,
                     truth->string());
          PrintPanicleAgreement(options->out_dir, *truth);
        }
      });
    };
  });
}

void RegisterEvaluate3d(CLI::App& app, const GlobalFlags& /*flags*/, Action* action) {
  CLI::App* group = app.get_subcommand("evaluate");
  auto options = std::make_shared<evaluation::Evaluate3dOptions>();
  CLI::App* cmd = group->add_subcommand("3d", "3D panicle IoU = TP/(TP+FP+FN) over the SRM's voxels");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);
  cmd->callback([=]() {
    *action = [=]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "evaluate 3d");
        const evaluation::Metrics3d m = evaluation::Evaluate3d(*options);
        fmt::print("SRM voxels {}  (labels transferred from the nearest truth voxel: {})\n", m.srm_voxels,
                   m.labels_transferred);
        fmt::print("TP {}  FP {}  FN {}  TN {}\n", m.tp, m.fp, m.fn, m.tn);
        fmt::print("IoU {:.4f}  precision {:.4f}  recall {:.4f}  F {:.4f}\n", m.iou, m.precision, m.recall,
                   m.f_measure);
      });
    };
  });
}

}  // namespace panicle3d::cli
