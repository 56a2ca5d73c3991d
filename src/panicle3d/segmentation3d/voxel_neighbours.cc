#include "panicle3d/segmentation3d/voxel_neighbours.h"

#include <algorithm>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace panicle3d::segmentation3d {
namespace {

// Calls visit(j) for every 26-neighbour j of the voxels in [begin, end), voxel by voxel
// in order (visit_voxel(i) first), neighbours ascending.
template <typename VisitVoxel, typename Visit>
void SweepNeighbours(const carving::Occupancy& voxels, std::size_t begin, std::size_t end, VisitVoxel&& visit_voxel,
                     Visit&& visit) {
  const VoxelGrid& grid = voxels.grid;
  const std::vector<std::uint64_t>& idx = voxels.indices;
  const std::int64_t nx = grid.dims.x(), nxy = std::int64_t(grid.dims.x()) * grid.dims.y();
  // Cursor per (dy, dz) row, advanced monotonically; rows in ascending offset order, so
  // the neighbours come out ascending.
  std::size_t cursor[9];
  for (int r = 0; r < 9; ++r) {
    const std::int64_t offset = (r % 3 - 1) * nx + (r / 3 - 1) * nxy - 1;
    const std::int64_t target = begin < end ? std::int64_t(idx[begin]) + offset : 0;
    cursor[r] = std::size_t(std::lower_bound(idx.begin(), idx.end(), std::uint64_t(std::max<std::int64_t>(target, 0))) -
                            idx.begin());
  }
  for (std::size_t i = begin; i < end; ++i) {
    visit_voxel(i);
    const Eigen::Vector3i v = grid.Coordinates(idx[i]);
    for (int r = 0; r < 9; ++r) {
      const int dy = r % 3 - 1, dz = r / 3 - 1;
      const int y = v.y() + dy, z = v.z() + dz;
      if (y < 0 || y >= grid.dims.y() || z < 0 || z >= grid.dims.z()) continue;
      const std::int64_t row_start = std::int64_t(idx[i]) + dy * nx + dz * nxy;  // (x, y+dy, z+dz)
      std::size_t& c = cursor[r];
      const std::int64_t first = row_start - (v.x() > 0 ? 1 : 0);
      while (c < idx.size() && std::int64_t(idx[c]) < first) ++c;
      const std::int64_t last = row_start + (v.x() + 1 < grid.dims.x() ? 1 : 0);
      for (std::size_t k = c; k < idx.size() && std::int64_t(idx[k]) <= last; ++k) {
        if (idx[k] != idx[i]) visit(std::uint32_t(k));
      }
    }
  }
}

}  // namespace

VoxelNeighbours Neighbours26(const carving::Occupancy& voxels) {
  const std::size_t n = voxels.indices.size();
  VoxelNeighbours rows;
  rows.offsets.assign(n + 1, 0);
  const tbb::blocked_range<std::size_t> all(0, n, 4096);
  tbb::parallel_for(all, [&](const tbb::blocked_range<std::size_t>& range) {
    std::size_t current = 0;
    SweepNeighbours(
        voxels, range.begin(), range.end(), [&](std::size_t i) { current = i; },
        [&](std::uint32_t) { ++rows.offsets[current + 1]; });
  });
  for (std::size_t i = 0; i < n; ++i) rows.offsets[i + 1] += rows.offsets[i];
  rows.targets.resize(rows.offsets[n]);
  tbb::parallel_for(all, [&](const tbb::blocked_range<std::size_t>& range) {
    std::uint64_t at = 0;
    SweepNeighbours(
        voxels, range.begin(), range.end(), [&](std::size_t i) { at = rows.offsets[i]; },
        [&](std::uint32_t j) { rows.targets[at++] = j; });
  });
  return rows;
}

}  // namespace panicle3d::segmentation3d
