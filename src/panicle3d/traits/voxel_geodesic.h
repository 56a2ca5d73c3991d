#pragma once
// Geodesic distances in a sparse voxel set's 26-neighbour graph, with the chamfer weights
// 10, 14 and 17 (face, edge and corner steps, in tenths of a voxel edge: within 2 % of
// 1, sqrt 2 and sqrt 3). Integer weights allow Dial's bucket queue: linear in the edges
// and deterministic, where a float heap would order ties by rounding.
#include <cstdint>
#include <vector>

#include "panicle3d/core/voxel_grid.h"
#include "panicle3d/segmentation3d/voxel_neighbours.h"

namespace panicle3d::traits {

inline constexpr std::uint32_t kUnreached = ~std::uint32_t(0);
inline constexpr double kChamferUnitsPerVoxel = 10.0;

// Chamfer weight of the step between two 26-neighbours, from their grid indices.
std::uint32_t ChamferStep(const VoxelGrid& grid, std::uint64_t from, std::uint64_t to);

class VoxelGeodesic {
 public:
  // `indices`: the voxel set (ascending), `neighbours` its Neighbours26 rows. `allowed`,
  // when given, keeps the walk to voxels v with allowed(v) (checked per target).
  VoxelGeodesic(const VoxelGrid& grid, const std::vector<std::uint64_t>& indices,
                const segmentation3d::VoxelNeighbours& neighbours);

  // Distances from `sources` (all at distance `start`), over voxels with
  // `region[v] == region_id` (region empty: every voxel). Voxels already reached keep a
  // shorter distance; so successive calls grow one distance field.
  void Grow(const std::vector<std::uint32_t>& sources, std::uint32_t start,
            const std::vector<std::uint32_t>& region = {}, std::uint32_t region_id = 0);

  const std::vector<std::uint32_t>& distance() const { return distance_; }
  // The neighbour each reached voxel was reached from (itself for a source).
  const std::vector<std::uint32_t>& parent() const { return parent_; }

 private:
  const VoxelGrid& grid_;
  const std::vector<std::uint64_t>& indices_;
  const segmentation3d::VoxelNeighbours& neighbours_;
  std::vector<std::uint32_t> distance_, parent_;
};

}  // namespace panicle3d::traits
