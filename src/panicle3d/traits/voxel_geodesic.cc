#include "panicle3d/traits/voxel_geodesic.h"

#include <array>

namespace panicle3d::traits {

std::uint32_t ChamferStep(const VoxelGrid& grid, std::uint64_t from, std::uint64_t to) {
  const Eigen::Vector3i a = grid.Coordinates(from), b = grid.Coordinates(to);
  const int axes = (a.x() != b.x()) + (a.y() != b.y()) + (a.z() != b.z());
  static constexpr std::array<std::uint32_t, 4> kWeights{0, 10, 14, 17};
  return kWeights[std::size_t(axes)];
}

VoxelGeodesic::VoxelGeodesic(const VoxelGrid& grid, const std::vector<std::uint64_t>& indices,
                             const segmentation3d::VoxelNeighbours& neighbours)
    : grid_(grid),
      indices_(indices),
      neighbours_(neighbours),
      distance_(indices.size(), kUnreached),
      parent_(indices.size(), kUnreached) {}

void VoxelGeodesic::Grow(const std::vector<std::uint32_t>& sources, std::uint32_t start,
                         const std::vector<std::uint32_t>& region, std::uint32_t region_id) {
  // Dial's algorithm: a ring of buckets one longer than the heaviest step holds every
  // distance still to settle; a voxel is settled when its bucket comes round with its
  // distance unchanged (stale entries are skipped).
  constexpr std::size_t kRing = 18;
  std::array<std::vector<std::uint32_t>, kRing> ring;
  std::size_t pending = 0;
  for (const std::uint32_t s : sources) {
    if (distance_[s] <= start) continue;
    distance_[s] = start;
    parent_[s] = s;
    ring[start % kRing].push_back(s);
    ++pending;
  }
  for (std::uint64_t d = start; pending > 0; ++d) {
    std::vector<std::uint32_t>& bucket = ring[d % kRing];
    for (std::size_t k = 0; k < bucket.size(); ++k) {
      const std::uint32_t v = bucket[k];
      --pending;
      if (distance_[v] != d) continue;
      for (std::uint64_t e = neighbours_.offsets[v]; e < neighbours_.offsets[v + 1]; ++e) {
        const std::uint32_t u = neighbours_.targets[e];
        if (!region.empty() && region[u] != region_id) continue;
        const std::uint64_t candidate = d + ChamferStep(grid_, indices_[v], indices_[u]);
        if (candidate >= distance_[u]) continue;
        distance_[u] = std::uint32_t(candidate);
        parent_[u] = v;
        ring[candidate % kRing].push_back(u);
        ++pending;
      }
    }
    bucket.clear();
  }
}

}  // namespace panicle3d::traits
