#include "panicle3d/carving/occupancy.h"

#include "panicle3d/core/error.h"

namespace panicle3d::carving {

std::uint64_t BrickOccupancy::TableBytes(const VoxelGrid& grid) {
  const auto bricks = [](int n) { return std::uint64_t((n + kBrick - 1) / kBrick); };
  return bricks(grid.dims.x()) * bricks(grid.dims.y()) * bricks(grid.dims.z()) * sizeof(std::int32_t);
}

BrickOccupancy::BrickOccupancy(const Occupancy& occupancy) : grid_(occupancy.grid) {
  bricks_ = (grid_.dims.array() + kBrick - 1) / kBrick;
  table_.assign(std::size_t(bricks_.x()) * bricks_.y() * bricks_.z(), -1);
  for (const std::uint64_t index : occupancy.indices) {
    const Eigen::Vector3i v = grid_.Coordinates(index);
    const std::size_t brick =
        (std::size_t(v.z() >> 3) * bricks_.y() + std::size_t(v.y() >> 3)) * bricks_.x() + std::size_t(v.x() >> 3);
    if (table_[brick] < 0) {
      if (bits_.size() / 8 >= std::size_t(INT32_MAX)) ThrowInternalError("BrickOccupancy: too many bricks");
      table_[brick] = std::int32_t(bits_.size() / 8);
      bits_.resize(bits_.size() + 8, 0);
    }
    const int bit = ((v.z() & 7) << 6) | ((v.y() & 7) << 3) | (v.x() & 7);
    bits_[std::size_t(table_[brick]) * 8 + (bit >> 6)] |= std::uint64_t(1) << (bit & 63);
  }
}

}  // namespace panicle3d::carving
