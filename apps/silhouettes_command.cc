// panicle3d silhouettes: plant masks of a folder of images, with the declared options of
// silhouette::SilhouettesOptions.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/silhouette/silhouettes_stage.h"

namespace panicle3d::cli {

void RegisterSilhouettes(CLI::App& app, const GlobalFlags& flags, Action* action) {
  auto options = std::make_shared<silhouette::SilhouettesOptions>();
  CLI::App* cmd = app.add_subcommand("silhouettes", "plant silhouette masks of a folder of images (paper eq. 1)");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);
  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "silhouettes");
        StderrProgress progress(flags.quiet);
        const silhouette::SilhouettesResult r = silhouette::ComputeSilhouettes(*options, progress.AsCallback());
        for (const auto& warning : r.warnings) spdlog::warn("{}", WithFlagNames(warning, set));
        std::uint64_t total = 0;
        for (const auto n : r.plant_pixels) total += n;
        fmt::print("silhouettes of {} images ({}) written to {}: {} plant pixels in all\n", r.images,
                   silhouette::ToString(options->segmentation.method), options->out_dir.string(), total);
      });
    };
  });
}

}  // namespace panicle3d::cli
