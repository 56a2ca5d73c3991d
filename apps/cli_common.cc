#include "cli_common.h"

#include "option_flags.h"

namespace panicle3d::cli {

void AddGridOptions(CLI::App* command, VoxelGrid* grid) {
  auto flags = std::make_shared<DeclaredFlags>(command, OptionSet::Declared(grid), false);
  command->parse_complete_callback([flags, grid]() { ApplyFlags(*flags, grid, ""); });
}

}  // namespace panicle3d::cli
