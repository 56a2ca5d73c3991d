// panicle3d reconstruct: SFS (SRM.ply), surface colours (SSRM.ply) and report.json.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/pipeline/reconstruct.h"

namespace panicle3d::cli {

void RegisterReconstruct(CLI::App& app, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<pipeline::ReconstructCommandOptions>();
  CLI::App* cmd = app.add_subcommand("reconstruct", "shape from silhouette (SRM.ply) and surface colours (SSRM.ply)");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), true);

  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "reconstruct");
        StderrProgress progress(flags.quiet);
        const pipeline::ReconstructResult r = pipeline::ReconstructAndWrite(*options, progress.AsCallback());
        for (const auto& warning : r.warnings) spdlog::warn("{}", WithFlagNames(warning, set));
        fmt::print("reconstructed {} views (decode reduction {}) into {}: SRM {} voxels, SSRM {} voxels\n",
                   r.view_names.size(), r.decode_reduction, options->out_dir.string(), r.srm.indices.size(),
                   r.ssrm.indices.size());
        for (const auto& s : r.stages) fmt::print("  {:<8} {:.2f} s\n", s.name, s.seconds);
      });
    };
  });
}

}  // namespace panicle3d::cli
