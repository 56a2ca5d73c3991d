#pragma once
// Pieces every subcommand shares: the global flags and how a command hands its work to
// main() so that all failures are reported in one place.
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "panicle3d/core/progress.h"
#include "panicle3d/pipeline/run.h"

namespace panicle3d::cli {

struct GlobalFlags {
  bool quiet = false;  // no progress on stderr
  std::string log_level = "info";
};

// A registered subcommand sets `action`; main() runs it after parsing.
using Action = std::function<void()>;

// `run` options as `batch` forwards them to every plant, parsed by `run`'s flags and
// range-checked; InputError naming the flag otherwise.
pipeline::RunOptions ParseRunOptions(const std::vector<std::string>& arguments);

void RegisterSimulate(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterCalibrate(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterTrain(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterSegment(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterEvaluate(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterTimestamps(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterSilhouettes(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterReconstruct(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterRun(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterBatch(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterReport(CLI::App& app, const GlobalFlags& flags, Action* action);
// Adds `evaluate 3d`; call after RegisterEvaluate.
void RegisterEvaluate3d(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterEvaluateTraits(CLI::App& app, const GlobalFlags& flags, Action* action);

}  // namespace panicle3d::cli
