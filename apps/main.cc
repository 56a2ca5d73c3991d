// panicle3d: one subcommand per pipeline stage. Commands only parse arguments and call
// the library; every failure ends here as a one-line message and an exit code.
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <tbb/global_control.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/interrupt.h"
#include "panicle3d/core/process_memory.h"
#include "panicle3d/segmentation2d/segnet_model.h"

namespace {

using namespace panicle3d;

// CLI11 reports a mistyped command as "a subcommand is required"; name it instead.
bool ReportUnknownCommand(const CLI::App& app, int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--log-level" || arg == "--threads") {
      ++i;
      continue;
    }
    if (arg.empty() || arg[0] == '-') continue;
    std::string names;
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) {
      names += (names.empty() ? "" : ", ") + sub->get_name();
      known = known || sub->get_name() == arg;
    }
    if (known) return false;
    std::fprintf(stderr, "panicle3d: error: unknown command '%s'; commands are: %s\n", arg.c_str(), names.c_str());
    return true;
  }
  return false;
}

// Parses the command line; returns the exit code when the program must end here (help,
// version, a usage error), or -1 to go on.
int Parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "panicle3d: error: %s (see panicle3d --help)\n", e.what());
    return 1;
  } catch (const InputError& e) {
    std::fprintf(stderr, "panicle3d: error: %s\n", e.what());
    return 1;
  }
  return -1;
}

// Whether `--name` (with '_' as '-') is a flag of the command that was given.
bool IsFlagOfCommand(const CLI::App& app, const std::string& name) {
  const CLI::App* command = &app;
  while (!command->get_subcommands().empty()) command = command->get_subcommands().front();
  const std::string flag = cli::FlagName(name);
  for (const CLI::Option* option : command->get_options()) {
    for (const std::string& long_name : option->get_lnames()) {
      if ("--" + long_name == flag) return true;
    }
  }
  return false;
}

// Runs the command's action; every failure ends here as one line and an exit code
// (docs/formats.md#exit-codes: 1 bad input or usage, 2 internal error). Options the
// library names in backquotes are shown as the command's flags.
int RunAction(const CLI::App& app, const cli::Action& action) {
  try {
    if (action) action();
    return 0;
  } catch (const InputError& e) {
    const std::string message =
        cli::WithFlagNames(e.what(), [&app](const std::string& name) { return IsFlagOfCommand(app, name); });
    std::fprintf(stderr, "panicle3d: error: %s\n", message.c_str());
    return 1;
  } catch (const Interrupted& e) {
    std::fprintf(stderr, "\npanicle3d: %s: stopped without leaving half-written output\n", e.what());
    // Die by the signal (its handler is SIG_DFL again), so that a calling shell loop or
    // batch sees a signal and stops too, rather than an exit code.
    std::fflush(stderr);
    ::raise(e.signal_number());
    return 128 + e.signal_number();
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the library did not check (a name too long, a folder without permission):
    // the user's to fix, unless the disk is full or failing.
    if (IsDiskFailure(e.code().value())) {
      std::fprintf(stderr, "panicle3d: error: %s; free disk space or choose another folder\n", e.what());
      return 2;
    }
    std::fprintf(stderr, "panicle3d: error: %s; check the path\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "panicle3d: internal error: %s (please report it)\n", e.what());
    return 2;
  }
}

}  // namespace

int main(int argc, char** argv) {
  KeepFreedMemoryForReuse();
  InstallInterruptHandler();
  CLI::App app{"panicle3d " PANICLE3D_VERSION ": 3D rice panicle models from turntable images (Panicle-3D)"};
  app.require_subcommand(1);
  app.fallthrough();
  app.set_version_flag("--version", PANICLE3D_VERSION);
  cli::GlobalFlags flags;
  app.add_flag("-q,--quiet", flags.quiet, "no progress output on stderr");
  int threads = 0;
  app.add_option("--threads", threads, "worker threads for every stage (default: one per core)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--log-level", flags.log_level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  cli::Action action;
  cli::RegisterSimulate(app, flags, &action);
  cli::RegisterCalibrate(app, flags, &action);
  cli::RegisterTrain(app, flags, &action);
  cli::RegisterSegment(app, flags, &action);
  cli::RegisterEvaluate(app, flags, &action);
  cli::RegisterTimestamps(app, flags, &action);
  cli::RegisterSilhouettes(app, flags, &action);
  cli::RegisterReconstruct(app, flags, &action);
  cli::RegisterRun(app, flags, &action);
  cli::RegisterBatch(app, flags, &action);
  cli::RegisterReport(app, flags, &action);
  cli::RegisterEvaluate3d(app, flags, &action);
  cli::RegisterEvaluateTraits(app, flags, &action);
  if (ReportUnknownCommand(app, argc, argv)) return 1;
  if (const int code = Parse(app, argc, argv); code >= 0) return code;

  auto logger = spdlog::stderr_color_mt("panicle3d");
  logger->set_pattern("panicle3d: %l: %v");
  logger->set_level(spdlog::level::from_str(flags.log_level));
  spdlog::set_default_logger(logger);
  // Limits TBB (every parallel stage) and torch (SegNet) for this process, e.g. for
  // plants computed side by side by `batch --jobs`.
  std::unique_ptr<tbb::global_control> thread_limit;
  if (threads > 0) {
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    segmentation2d::SegNetModel::SetThreads(threads);
  }
  return RunAction(app, action);
}
