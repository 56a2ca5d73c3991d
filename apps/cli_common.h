#pragma once
// Pieces every subcommand shares: the global flags, grid options, and how a command
// hands its work to main() so that all failures are reported in one place.
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "panicle3d/core/progress.h"
#include "panicle3d/core/voxel_grid.h"

namespace panicle3d::cli {

struct GlobalFlags {
  bool quiet = false;            // no progress on stderr
  std::string log_level = "info";
};

// A registered subcommand sets `action`; main() runs it after parsing.
using Action = std::function<void()>;

// --grid-origin x,y,z --grid-dims nx,ny,nz --voxel-mm s (DESIGN.md), applied on parse.
void AddGridOptions(CLI::App* command, VoxelGrid* grid);

void RegisterSimulate(CLI::App& app, const GlobalFlags& flags, Action* action);

}  // namespace panicle3d::cli
