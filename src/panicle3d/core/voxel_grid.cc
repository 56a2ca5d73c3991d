#include "panicle3d/core/voxel_grid.h"

#include <cmath>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"

namespace panicle3d {

void VoxelGrid::Check(const std::string& source) const {
  if (!origin_mm.allFinite()) ThrowInputError("{}: grid origin must be finite", source);
  if (!std::isfinite(voxel_mm) || voxel_mm <= 0 || voxel_mm > 1000) {
    ThrowInputError("{}: voxel size {} mm is impossible; use a positive size such as 1", source, voxel_mm);
  }
  if ((dims.array() <= 0).any() || (dims.array() > 65536).any()) {
    ThrowInputError("{}: grid dimensions {}x{}x{} must each be between 1 and 65536", source, dims.x(), dims.y(),
                    dims.z());
  }
  if (VoxelCount() > (std::uint64_t(1) << 40)) {
    ThrowInputError("{}: grid of {} voxels is too large (limit 2^40); use fewer or larger voxels", source,
                    VoxelCount());
  }
}

void VoxelGrid::Declare(OptionSet& set) {
  set.Vector("grid_origin", &origin_mm, "grid corner x,y,z in mm, plant frame");
  set.Vector("grid_dims", &dims, "voxels along x,y,z").Range(1, 65536);
  set.Number("voxel_mm", &voxel_mm, "voxel edge in mm").Positive().Max(1000);
}

void VoxelGrid::CheckDeclared() const {
  CheckDeclaredRanges(*this);
  if (VoxelCount() > (std::uint64_t(1) << 40)) {
    ThrowOptionError("grid_dims", "a grid of {} voxels is too large (limit 2^40); use fewer or larger voxels",
                     VoxelCount());
  }
}

}  // namespace panicle3d
