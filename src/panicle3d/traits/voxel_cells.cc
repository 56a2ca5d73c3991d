#include "panicle3d/traits/voxel_cells.h"

#include <algorithm>
#include <cmath>

namespace panicle3d::traits {

int CellVoxels(double bridge_mm, double voxel_mm) { return std::max(1, int(std::lround(bridge_mm / voxel_mm))); }

VoxelCells GroupIntoCells(const VoxelGrid& grid, const std::vector<std::uint64_t>& indices, int cell_voxels) {
  VoxelCells c;
  c.cells.grid.origin_mm = grid.origin_mm;
  c.cells.grid.voxel_mm = grid.voxel_mm * cell_voxels;
  c.cells.grid.dims = (grid.dims.array() + cell_voxels - 1) / cell_voxels;
  std::vector<std::uint64_t> cell_index(indices.size());
  for (std::size_t i = 0; i < indices.size(); ++i) {
    const Eigen::Vector3i v = grid.Coordinates(indices[i]) / cell_voxels;
    cell_index[i] = c.cells.grid.Index(v.x(), v.y(), v.z());
  }
  c.cells.indices = cell_index;
  std::sort(c.cells.indices.begin(), c.cells.indices.end());
  c.cells.indices.erase(std::unique(c.cells.indices.begin(), c.cells.indices.end()), c.cells.indices.end());
  c.cell_of.resize(indices.size());
  c.voxel_count.assign(c.cells.indices.size(), 0);
  c.centroid.assign(c.cells.indices.size(), Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < indices.size(); ++i) {
    const auto at = std::uint32_t(std::lower_bound(c.cells.indices.begin(), c.cells.indices.end(), cell_index[i]) -
                                  c.cells.indices.begin());
    c.cell_of[i] = at;
    ++c.voxel_count[at];
    const Eigen::Vector3i v = grid.Coordinates(indices[i]);
    c.centroid[at] += grid.Centre(v.x(), v.y(), v.z());
  }
  for (std::size_t k = 0; k < c.centroid.size(); ++k) c.centroid[k] /= double(c.voxel_count[k]);
  c.rows = segmentation3d::Neighbours26(c.cells);
  return c;
}

}  // namespace panicle3d::traits
