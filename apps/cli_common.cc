#include "cli_common.h"

#include "panicle3d/core/error.h"

namespace panicle3d::cli {

void AddGridOptions(CLI::App* command, VoxelGrid* grid) {
  command->add_option_function<std::vector<double>>(
             "--grid-origin", [grid](const std::vector<double>& v) { grid->origin_mm = {v[0], v[1], v[2]}; },
             "grid corner x,y,z in mm, plant frame (default -512,-512,0)")
      ->delimiter(',')
      ->expected(3);
  command->add_option_function<std::vector<int>>(
             "--grid-dims", [grid](const std::vector<int>& v) { grid->dims = {v[0], v[1], v[2]}; },
             "voxels along x,y,z (default 1024,1024,1000)")
      ->delimiter(',')
      ->expected(3);
  command->add_option("--voxel-mm", grid->voxel_mm, "voxel edge in mm (default 1)");
}

}  // namespace panicle3d::cli
