// panicle3d report DIR: rebuilds the report.html of a run's or a batch's output folder.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/report/rebuild.h"

namespace panicle3d::cli {

void RegisterReport(CLI::App& app, const GlobalFlags& /*flags*/, Action* action) {
  auto options = std::make_shared<report::ReportOptions>();
  auto dir = std::make_shared<std::filesystem::path>();
  CLI::App* cmd = app.add_subcommand("report", "rebuild report.html of a run's or a batch's output folder");
  cmd->add_option("dir", *dir, "the output folder of `panicle3d run` or `panicle3d batch`")->required();
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);
  cmd->callback([=]() {
    *action = [=]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "report");
        const report::ReportResult r = report::RebuildReport(*dir, *options);
        for (const auto& note : r.notes) spdlog::warn("{}", note);
        if (!r.batch) {
          fmt::print("{} ({:.1f} MB): {} of {} points in the viewer\n", r.path.string(), double(r.bytes) / 1e6,
                     r.points_shown, r.points_total);
        } else {
          fmt::print("{} ({:.1f} MB): {} plants\n", r.path.string(), double(r.bytes) / 1e6, r.rows);
        }
      });
    };
  });
}

}  // namespace panicle3d::cli
