// panicle3d timestamps: a timestamps file from the capture times in the views' EXIF, with
// the declared options of ExifTimestampsOptions.
#include <fmt/format.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/core/exif.h"

namespace panicle3d::cli {

void RegisterTimestamps(CLI::App& app, const GlobalFlags&, Action* action) {
  auto options = std::make_shared<ExifTimestampsOptions>();
  CLI::App* cmd = app.add_subcommand("timestamps", "write a timestamps file from the capture times in the views' EXIF");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);
  cmd->callback([=]() {
    *action = [=]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "timestamps");
        const std::vector<TimedImage> times = WriteExifTimestamps(*options);
        double first = times.front().time_ms, last = first;
        for (const TimedImage& t : times) {
          first = std::min(first, t.time_ms);
          last = std::max(last, t.time_ms);
        }
        fmt::print("{} capture times from EXIF, {:.3f} s from first to last -> {}\n", times.size(),
                   (last - first) / 1000.0, options->out_path.string());
      });
    };
  });
}

}  // namespace panicle3d::cli
