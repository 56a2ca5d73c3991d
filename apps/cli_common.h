#pragma once
// Pieces every subcommand shares: the global flags, grid options, and how a command
// hands its work to main() so that all failures are reported in one place.
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "panicle3d/core/progress.h"
#include "panicle3d/core/voxel_grid.h"

namespace panicle3d::pipeline {
struct ReconstructOptions;
}  // namespace panicle3d::pipeline

namespace panicle3d::cli {

struct GlobalFlags {
  bool quiet = false;            // no progress on stderr
  std::string log_level = "info";
};

// A registered subcommand sets `action`; main() runs it after parsing.
using Action = std::function<void()>;

// --grid-origin x,y,z --grid-dims nx,ny,nz --voxel-mm s (DESIGN.md), applied on parse.
void AddGridOptions(CLI::App* command, VoxelGrid* grid);

// The inputs `reconstruct` and `run` share (reconstruct_options.cc): images, rig, view
// poses, silhouettes, decode reduction, memory and grid; and their report parameters.
void AddReconstructOptions(CLI::App* cmd, pipeline::ReconstructOptions* options, std::string* method,
                           double* memory_gb);
nlohmann::json ReconstructParameters(const pipeline::ReconstructOptions& options, const std::string& method);

void RegisterSimulate(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterCalibrate(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterTrain(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterSegment(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterEvaluate(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterSilhouettes(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterReconstruct(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterRun(CLI::App& app, const GlobalFlags& flags, Action* action);
void RegisterBatch(CLI::App& app, const GlobalFlags& flags, Action* action);
// Adds `evaluate 3d`; call after RegisterEvaluate.
void RegisterEvaluate3d(CLI::App& app, const GlobalFlags& flags, Action* action);

}  // namespace panicle3d::cli
