#include "panicle3d/simulation/truth_voxels.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include "panicle3d/core/error.h"

namespace panicle3d::simulation {

std::size_t TruthVoxels::PanicleCount() const {
  return std::size_t(std::count(is_panicle.begin(), is_panicle.end(), std::uint8_t(1)));
}

std::vector<std::size_t> TruthVoxels::VoxelsPerPanicle(int panicles) const {
  std::vector<std::size_t> counts(std::size_t(std::max(0, panicles)) + 1, 0);
  for (std::uint16_t id : panicle) {
    if (id >= counts.size()) ThrowInternalError("truth voxel of panicle {} beyond the plant's {}", id, panicles);
    ++counts[id];
  }
  return counts;
}

TruthVoxels VoxelizePlant(const std::vector<Primitive>& primitives, const VoxelGrid& grid) {
  // Each entry packs (voxel index << 17 | panicle bit << 16 | panicle id): sorting brings a
  // voxel's entries together, its panicle ones last and in ascending id. Indices stay below
  // 2^40 (VoxelGrid::Check), so the packing cannot overflow.
  tbb::enumerable_thread_specific<std::vector<std::uint64_t>> local_entries;
  tbb::enumerable_thread_specific<std::uint64_t> local_outside(0);
  tbb::parallel_for(std::size_t(0), primitives.size(), [&](std::size_t p) {
    const Primitive& primitive = primitives[p];
    if (primitive.label == SurfaceLabel::kBackground) return;
    const std::uint64_t tag =
        primitive.label == SurfaceLabel::kPanicle ? (std::uint64_t(1) << 16) | primitive.panicle : 0;
    const Bounds bounds = PrimitiveBounds(primitive);
    // Voxels whose centres can lie inside the bounds.
    const Eigen::Vector3d lo = (bounds.min - grid.origin_mm) / grid.voxel_mm - Eigen::Vector3d::Constant(0.5);
    const Eigen::Vector3d hi = (bounds.max - grid.origin_mm) / grid.voxel_mm - Eigen::Vector3d::Constant(0.5);
    auto& entries = local_entries.local();
    auto& outside = local_outside.local();
    for (long k = long(std::ceil(lo.z())); k <= long(std::floor(hi.z())); ++k) {
      for (long j = long(std::ceil(lo.y())); j <= long(std::floor(hi.y())); ++j) {
        for (long i = long(std::ceil(lo.x())); i <= long(std::floor(hi.x())); ++i) {
          const Eigen::Vector3d centre =
              grid.origin_mm + (Eigen::Vector3d(i, j, k).array() + 0.5).matrix() * grid.voxel_mm;
          if (!PrimitiveContains(primitive, centre)) continue;
          if (i < 0 || j < 0 || k < 0 || i >= grid.dims.x() || j >= grid.dims.y() || k >= grid.dims.z()) {
            ++outside;
            continue;
          }
          entries.push_back((grid.Index(int(i), int(j), int(k)) << 17) | tag);
        }
      }
    }
  });
  std::vector<std::uint64_t> entries;
  for (auto& local : local_entries) entries.insert(entries.end(), local.begin(), local.end());
  tbb::parallel_sort(entries.begin(), entries.end());
  TruthVoxels truth;
  for (std::uint64_t outside : local_outside) truth.outside_grid += outside;
  for (std::size_t i = 0; i < entries.size();) {
    const std::uint64_t index = entries[i] >> 17;
    std::uint8_t is_panicle = 0;
    std::uint16_t panicle = 0;
    for (; i < entries.size() && (entries[i] >> 17) == index; ++i) {
      is_panicle |= std::uint8_t((entries[i] >> 16) & 1);
      if (panicle == 0) panicle = std::uint16_t(entries[i] & 0xFFFF);
    }
    truth.indices.push_back(index);
    truth.is_panicle.push_back(is_panicle);
    truth.panicle.push_back(panicle);
  }
  return truth;
}

}  // namespace panicle3d::simulation
