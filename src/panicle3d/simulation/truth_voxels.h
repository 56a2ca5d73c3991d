#pragma once
// Ground-truth occupancy of the simulated plant on a voxel grid: a voxel is occupied iff
// its centre lies inside a plant primitive, and panicle iff inside a panicle primitive.
// Centre sampling (not "any overlap") keeps every truth voxel centre inside the solid
// the images show, which is what SFS can be held to. A panicle voxel belongs to the
// lowest-numbered panicle whose organs contain its centre (entangled panicles can share one).
#include <cstdint>
#include <vector>

#include "panicle3d/core/voxel_grid.h"
#include "panicle3d/simulation/primitives.h"

namespace panicle3d::simulation {

struct TruthVoxels {
  std::vector<std::uint64_t> indices;    // VoxelGrid::Index, ascending, unique
  std::vector<std::uint8_t> is_panicle;  // parallel to indices: 0 plant, 1 panicle
  std::vector<std::uint16_t> panicle;    // parallel to indices: Primitive::panicle, 0 where not panicle
  std::uint64_t outside_grid = 0;        // plant voxels that fell outside the grid (dropped)

  std::size_t PanicleCount() const;
  // Voxels per panicle id: element k counts panicle k's (element 0: the non-panicle ones).
  std::vector<std::size_t> VoxelsPerPanicle(int panicles) const;
};

TruthVoxels VoxelizePlant(const std::vector<Primitive>& primitives, const VoxelGrid& grid);

}  // namespace panicle3d::simulation
