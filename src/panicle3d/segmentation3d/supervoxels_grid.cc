// VCCS on the voxel grid (see supervoxels.h for what matches PCL and what does not).
#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>
#include <Eigen/Core>

#include "panicle3d/segmentation3d/supervoxels.h"
#include "panicle3d/segmentation3d/voxel_lookup.h"

namespace panicle3d::segmentation3d::internal {
namespace {

// PCL's seeding: one candidate per occupied cell of the seed lattice (the cell's voxel
// nearest the cell centre), kept if more than 0.05 pi r^2 / voxel^2 voxels lie within
// r = seed / 2 of it (PCL's "1/20 of a planar slice" rule against seeds on specks).
std::vector<std::uint32_t> SelectSeeds(const carving::Occupancy& srm, const VoxelLookup& lookup,
                                       const std::vector<Eigen::Vector3f>& position, double seed_mm) {
  const VoxelGrid& grid = srm.grid;
  const double voxel = grid.voxel_mm;
  const std::size_t n = srm.indices.size();
  // Lattice cells centred on voxel centres, as PCL's seed octree (its first leaf is
  // centred on a point), anchored at the lowest corner so the keys stay non-negative.
  Eigen::Vector3f lo = position[0];
  for (const Eigen::Vector3f& p : position) lo = lo.cwiseMin(p);
  lo -= Eigen::Vector3f::Constant(0.5f * float(seed_mm));
  // Cell of each voxel, then voxels grouped by cell (cell key order, then index order).
  std::vector<std::pair<std::uint64_t, std::uint32_t>> by_cell(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    const Eigen::Vector3f c = ((position[i] - lo) / float(seed_mm)).array().floor();
    const std::uint64_t key = (std::uint64_t(c.z()) << 42) | (std::uint64_t(c.y()) << 21) | std::uint64_t(c.x());
    by_cell[i] = {key, std::uint32_t(i)};
  });
  std::sort(by_cell.begin(), by_cell.end());

  std::vector<std::uint32_t> candidates;
  for (std::size_t begin = 0; begin < n;) {
    std::size_t end = begin;
    while (end < n && by_cell[end].first == by_cell[begin].first) ++end;
    const std::uint64_t key = by_cell[begin].first;
    const Eigen::Vector3f centre =
        lo + float(seed_mm) * (Eigen::Vector3f(float(key & 0x1fffff), float((key >> 21) & 0x1fffff), float(key >> 42)) +
                               Eigen::Vector3f::Constant(0.5f));
    std::uint32_t best = by_cell[begin].second;
    float best_d = std::numeric_limits<float>::infinity();
    for (std::size_t k = begin; k < end; ++k) {
      const float d = (position[by_cell[k].second] - centre).squaredNorm();
      if (d < best_d) best_d = d, best = by_cell[k].second;
    }
    candidates.push_back(best);
    begin = end;
  }

  const double radius = 0.5 * seed_mm;
  const double min_points = 0.05 * radius * radius * M_PI / (voxel * voxel);
  const int reach = int(std::floor(radius / voxel));
  std::vector<std::uint8_t> keep(candidates.size(), 0);
  tbb::parallel_for(std::size_t(0), candidates.size(), [&](std::size_t s) {
    const Eigen::Vector3i v = grid.Coordinates(srm.indices[candidates[s]]);
    std::size_t count = 0;
    for (int dz = -reach; dz <= reach; ++dz) {
      for (int dy = -reach; dy <= reach; ++dy) {
        for (int dx = -reach; dx <= reach; ++dx) {
          if (voxel * voxel * double(dx * dx + dy * dy + dz * dz) > radius * radius) continue;
          const Eigen::Vector3i q = v + Eigen::Vector3i(dx, dy, dz);
          if (grid.Contains(q) && lookup.Find(grid.Index(q.x(), q.y(), q.z())) != VoxelLookup::kAbsent) ++count;
        }
      }
    }
    keep[s] = double(count) > min_points;
  });
  std::vector<std::uint32_t> seeds;
  for (std::size_t s = 0; s < candidates.size(); ++s) {
    if (keep[s]) seeds.push_back(candidates[s]);
  }
  return seeds;
}

}  // namespace

std::vector<std::uint32_t> GridSupervoxelLabels(const carving::Occupancy& srm, const VoxelNeighbours& adjacency,
                                                double seed_resolution_mm) {
  const VoxelGrid& grid = srm.grid;
  const std::size_t n = srm.indices.size();
  std::vector<Eigen::Vector3f> position(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    const Eigen::Vector3i v = grid.Coordinates(srm.indices[i]);
    position[i] = (grid.Centre(v.x(), v.y(), v.z()) - grid.origin_mm).cast<float>();
  });
  const VoxelLookup lookup(srm.indices);
  const std::vector<std::uint32_t> seeds = SelectSeeds(srm, lookup, position, seed_resolution_mm);

  // owner 0 = unclaimed; supervoxel s (1-based) owns the voxels with owner == s.
  std::vector<std::uint32_t> owner(n, kUnlabelled);
  std::vector<float> distance(n, std::numeric_limits<float>::infinity());  // squared, to the owner's centroid
  const std::size_t count = seeds.size();
  std::vector<Eigen::Vector3f> centroid(count + 1, Eigen::Vector3f::Zero());
  std::vector<std::uint8_t> alive(count + 1, 1);
  alive[0] = 0;
  for (std::size_t s = 0; s < count; ++s) {
    owner[seeds[s]] = std::uint32_t(s + 1);
    distance[seeds[s]] = 0;
    centroid[s + 1] = position[seeds[s]];
  }
  // Voxels of each supervoxel, rebuilt after every round (counting sort by owner, so in
  // index order).
  std::vector<std::uint64_t> first(count + 2, 0);
  std::vector<std::uint32_t> members;
  auto rebuild_members = [&]() {
    std::fill(first.begin(), first.end(), 0);
    for (std::size_t i = 0; i < n; ++i) ++first[owner[i] + 1];
    for (std::size_t s = 1; s < first.size(); ++s) first[s] += first[s - 1];
    members.resize(n);
    std::vector<std::uint64_t> fill(first.begin(), first.end() - 1);
    for (std::size_t i = 0; i < n; ++i) members[fill[owner[i]]++] = std::uint32_t(i);
  };

  const int rounds = int(1.8f * float(seed_resolution_mm) / float(grid.voxel_mm)) - 1;
  for (int round = 0; round < rounds; ++round) {
    rebuild_members();
    for (std::uint32_t s = 1; s <= count; ++s) {
      if (!alive[s]) continue;
      for (std::uint64_t m = first[s]; m < first[s + 1]; ++m) {
        const std::uint32_t leaf = members[m];
        if (owner[leaf] != s) continue;  // stolen earlier in this round
        for (std::uint64_t e = adjacency.offsets[leaf]; e < adjacency.offsets[leaf + 1]; ++e) {
          const std::uint32_t j = adjacency.targets[e];
          if (owner[j] == s) continue;
          const float d = (position[j] - centroid[s]).squaredNorm();
          if (d < distance[j]) {
            distance[j] = d;
            owner[j] = s;
          }
        }
      }
    }
    // Centroids of what each supervoxel owns now; empty ones are gone for good.
    std::vector<Eigen::Vector3d> sum(count + 1, Eigen::Vector3d::Zero());
    std::vector<std::uint32_t> size(count + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      sum[owner[i]] += position[i].cast<double>();
      ++size[owner[i]];
    }
    for (std::uint32_t s = 1; s <= count; ++s) {
      if (size[s] == 0) {
        alive[s] = 0;
      } else {
        centroid[s] = (sum[s] / double(size[s])).cast<float>();
      }
    }
  }
  return owner;
}

}  // namespace panicle3d::segmentation3d::internal
