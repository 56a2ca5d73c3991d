#pragma once
// A voxel set seen through coarser cells: `cell` voxels per edge, a cell occupied when it
// holds a voxel of the set. SFS at 1 mm loses the thinnest branches of a panicle in some
// views, so one panicle's voxels come in many pieces a few voxels apart; 26-neighbour
// cells bridge such gaps, so pieces of one panicle stay one region.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "panicle3d/carving/occupancy.h"
#include "panicle3d/segmentation3d/voxel_neighbours.h"

namespace panicle3d::traits {

struct VoxelCells {
  carving::Occupancy cells;                // the coarse grid and its occupied cells, ascending
  std::vector<std::uint32_t> cell_of;      // per voxel of the set: its cell's position
  std::vector<std::uint32_t> voxel_count;  // per cell
  std::vector<Eigen::Vector3d> centroid;   // per cell: mean centre of its voxels, mm
  segmentation3d::VoxelNeighbours rows;    // the cells' 26-neighbour rows
};

// Cell edge in voxels for a bridge of `bridge_mm` on voxels of `voxel_mm` (at least 1).
int CellVoxels(double bridge_mm, double voxel_mm);

// `indices`: ascending indices on `grid`; `cell_voxels` >= 1.
VoxelCells GroupIntoCells(const VoxelGrid& grid, const std::vector<std::uint64_t>& indices, int cell_voxels);

}  // namespace panicle3d::traits
