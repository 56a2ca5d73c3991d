#pragma once
// The 26-neighbourhoods of a sparse voxel set as compressed rows: the neighbours of voxel
// i (a position in Occupancy::indices) are targets[offsets[i] .. offsets[i+1]), ascending.
// Built by sorted sweeps, not hashing: the indices are sorted, so for each of the nine
// (dy, dz) offsets the candidates idx + dy*nx + dz*nx*ny - 1 .. + 1 of consecutive voxels
// are found by one forward-moving cursor. Supervoxel clustering, the unlabelled-voxel
// fill and supervoxel adjacency all walk these rows.
#include <cstdint>
#include <vector>

#include "panicle3d/carving/occupancy.h"

namespace panicle3d::segmentation3d {

struct VoxelNeighbours {
  std::vector<std::uint64_t> offsets;  // size n + 1
  std::vector<std::uint32_t> targets;
};

VoxelNeighbours Neighbours26(const carving::Occupancy& voxels);

}  // namespace panicle3d::segmentation3d
