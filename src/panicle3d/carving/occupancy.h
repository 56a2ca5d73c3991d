#pragma once
// Sparse voxel occupancy: the carved shoot model (SRM) as sorted voxel indices, and a
// bit-brick map for O(1) "is this voxel occupied" lookups that costs 4 bytes per 8^3
// brick of the grid plus 64 bytes per non-empty brick (the default 1 mm grid: 8 MB).
#include <cstdint>
#include <vector>

#include "panicle3d/core/voxel_grid.h"

namespace panicle3d::carving {

struct Occupancy {
  VoxelGrid grid;
  std::vector<std::uint64_t> indices;  // VoxelGrid::Index, ascending, unique
};

class BrickOccupancy {
 public:
  static constexpr int kBrick = 8;
  // Bytes of the brick table for `grid` (checked by callers before constructing).
  static std::uint64_t TableBytes(const VoxelGrid& grid);

  explicit BrickOccupancy(const Occupancy& occupancy);

  const VoxelGrid& grid() const { return grid_; }
  // False outside the grid.
  bool Occupied(int i, int j, int k) const {
    if (i < 0 || j < 0 || k < 0 || i >= grid_.dims.x() || j >= grid_.dims.y() || k >= grid_.dims.z()) return false;
    const std::int32_t slot =
        table_[(std::size_t(k >> 3) * bricks_.y() + std::size_t(j >> 3)) * bricks_.x() + std::size_t(i >> 3)];
    if (slot < 0) return false;
    const int bit = ((k & 7) << 6) | ((j & 7) << 3) | (i & 7);
    return (bits_[std::size_t(slot) * 8 + (bit >> 6)] >> (bit & 63)) & 1u;
  }

 private:
  VoxelGrid grid_;
  Eigen::Vector3i bricks_;
  std::vector<std::int32_t> table_;  // brick -> slot in bits_ / 8, or -1
  std::vector<std::uint64_t> bits_;  // 512 bits per non-empty brick
};

}  // namespace panicle3d::carving
