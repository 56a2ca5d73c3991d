#include "panicle3d/core/voxel_grid.h"

#include <cmath>

#include "panicle3d/core/error.h"

namespace panicle3d {

void VoxelGrid::Check(const std::string& source) const {
  if (!origin_mm.allFinite()) ThrowInputError("{}: grid origin must be finite", source);
  if (!std::isfinite(voxel_mm) || voxel_mm <= 0 || voxel_mm > 1000) {
    ThrowInputError("{}: voxel size {} mm is impossible; use a positive size such as 1", source, voxel_mm);
  }
  if ((dims.array() <= 0).any() || (dims.array() > 65536).any()) {
    ThrowInputError("{}: grid dimensions {}x{}x{} must each be between 1 and 65536", source, dims.x(),
                    dims.y(), dims.z());
  }
  if (VoxelCount() > (std::uint64_t(1) << 40)) {
    ThrowInputError("{}: grid of {} voxels is too large (limit 2^40); use fewer or larger voxels",
                    source, VoxelCount());
  }
}

}  // namespace panicle3d
