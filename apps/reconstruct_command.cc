// panicle3d reconstruct: parses options into ReconstructOptions, runs the stage and
// writes SRM.ply, SSRM.ply and report.json.
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "panicle3d/core/staging_directory.h"
#include "panicle3d/pipeline/reconstruct.h"

namespace panicle3d::cli {

void RegisterReconstruct(CLI::App& app, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<pipeline::ReconstructOptions>();
  auto method = std::make_shared<std::string>("eq1");
  auto out_dir = std::make_shared<std::filesystem::path>();
  auto overwrite = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("reconstruct", "shape from silhouette (SRM.ply) and surface colours (SSRM.ply)");
  auto memory_gb = std::make_shared<double>(0.0);
  AddReconstructOptions(cmd, options.get(), method.get(), memory_gb.get());
  cmd->add_option("--out", *out_dir, "output folder (created)")->required();
  cmd->add_flag("--overwrite", *overwrite, "replace an existing output folder");

  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      options->segmentation.method = silhouette::ParseSilhouetteMethod(*method);
      options->memory_budget_bytes = std::uint64_t(*memory_gb * double(1ull << 30));
      StderrProgress progress(flags.quiet);
      // Before the work, not only when writing the result.
      StagingDirectory::CheckDestination(*out_dir, *overwrite, options->InputPaths());
      const pipeline::ReconstructResult r = pipeline::Reconstruct(*options, progress.AsCallback());
      for (const auto& warning : r.warnings) spdlog::warn("{}", warning);
      const nlohmann::json parameters = ReconstructParameters(*options, *method);
      pipeline::WriteReconstruction(*out_dir, *overwrite, r, "reconstruct", parameters, options->InputPaths());
      fmt::print("reconstructed {} views (decode reduction {}) into {}: SRM {} voxels, SSRM {} voxels\n",
                 r.view_names.size(), r.decode_reduction, out_dir->string(), r.srm.indices.size(),
                 r.ssrm.indices.size());
      for (const auto& s : r.stages) fmt::print("  {:<8} {:.2f} s\n", s.name, s.seconds);
    };
  });
}

}  // namespace panicle3d::cli
