#include "panicle3d/segmentation3d/supervoxels.h"

#include <algorithm>
#include <map>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"

namespace panicle3d::segmentation3d {

void SupervoxelOptions::Declare(OptionSet& set) {
  set.Enum("vccs", &backend, {{SupervoxelBackend::kGrid, "grid"}, {SupervoxelBackend::kPcl, "pcl"}},
           "supervoxel implementation: grid (fast) or pcl (PCL's, the reference)");
  set.Number("vccs_voxel_mm", &voxel_resolution_mm, "VCCS voxel resolution in mm (0: the grid's voxel size)")
      .Range(0, 100);
  set.Number("seed_mm", &seed_resolution_mm, "VCCS seed spacing in mm").Positive().Max(1000);
}

void SupervoxelOptions::Check() const { CheckDeclaredRanges(*this); }

double SupervoxelOptions::CheckForGrid(double grid_voxel_mm) const {
  Check();
  const double voxel_resolution = voxel_resolution_mm > 0 ? voxel_resolution_mm : grid_voxel_mm;
  if (seed_resolution_mm < voxel_resolution) {
    ThrowOptionError("seed_mm", "{} must be at least the voxel resolution ({} mm)", seed_resolution_mm,
                     voxel_resolution);
  }
  if (backend == SupervoxelBackend::kGrid && voxel_resolution != grid_voxel_mm) {
    ThrowOptionError("vccs_voxel_mm",
                     "{}: the grid implementation clusters the SRM's own {} mm voxels; use `vccs` pcl for another "
                     "resolution",
                     voxel_resolution, grid_voxel_mm);
  }
  return voxel_resolution;
}

Supervoxels ComputeSupervoxels(const carving::Occupancy& srm, const SupervoxelOptions& options,
                               const ProgressCallback& progress) {
  const double voxel_resolution = options.CheckForGrid(srm.grid.voxel_mm);
  if (srm.indices.empty()) ThrowInputError("the shoot model (SRM) has no voxels: nothing to segment");
  ReportProgress(progress, "supervoxels", 0, 1);
  const VoxelNeighbours neighbours = Neighbours26(srm);
  const std::vector<std::uint32_t> raw =
      options.backend == SupervoxelBackend::kPcl
          ? internal::PclSupervoxelLabels(srm, voxel_resolution, options.seed_resolution_mm)
          : internal::GridSupervoxelLabels(srm, neighbours, options.seed_resolution_mm);
  Supervoxels result = internal::FinishSupervoxels(srm, neighbours, raw);
  ReportProgress(progress, "supervoxels", 1, 1);
  return result;
}

namespace internal {

Supervoxels FinishSupervoxels(const carving::Occupancy& srm, const VoxelNeighbours& neighbours,
                              const std::vector<std::uint32_t>& raw_labels) {
  if (raw_labels.size() != srm.indices.size()) {
    ThrowInternalError("supervoxels: {} labels for {} SRM voxels", raw_labels.size(), srm.indices.size());
  }
  Supervoxels result;
  std::map<std::uint32_t, std::uint32_t> dense;  // raw label -> 0-based id, ascending
  for (const std::uint32_t l : raw_labels) {
    if (l != kUnlabelled) dense.emplace(l, 0);
  }
  std::uint32_t next = 0;
  for (auto& entry : dense) entry.second = next++;

  // Voxels no seed reached: join a labelled 26-neighbour, or stand alone.
  const std::uint32_t kUnset = ~std::uint32_t(0);
  result.label.resize(srm.indices.size());
  for (std::size_t i = 0; i < raw_labels.size(); ++i) {
    result.label[i] = raw_labels[i] != kUnlabelled ? dense.at(raw_labels[i]) : kUnset;
  }
  for (std::size_t i = 0; i < result.label.size(); ++i) {
    if (result.label[i] != kUnset) continue;
    for (std::uint64_t e = neighbours.offsets[i]; e < neighbours.offsets[i + 1] && result.label[i] == kUnset; ++e) {
      result.label[i] = result.label[neighbours.targets[e]];
    }
    if (result.label[i] == kUnset) result.label[i] = next++;
  }

  // Centroids from our own voxel centres, in a fixed order.
  const VoxelGrid& grid = srm.grid;
  result.centroids.assign(next, Eigen::Vector3d::Zero());
  std::vector<std::uint32_t> counts(next, 0);
  for (std::size_t i = 0; i < srm.indices.size(); ++i) {
    const Eigen::Vector3i v = grid.Coordinates(srm.indices[i]);
    result.centroids[result.label[i]] += grid.Centre(v.x(), v.y(), v.z());
    ++counts[result.label[i]];
  }
  for (std::uint32_t s = 0; s < next; ++s) result.centroids[s] /= double(counts[s]);

  // Adjacency from the voxels themselves: two supervoxels touch iff a voxel of one is a
  // 26-neighbour of a voxel of the other. PCL's getSupervoxelAdjacency() was measured to
  // give the interior supervoxels of a solid block no neighbours at all (its octree
  // adjacency is built for surface scans), which would disable the internal rule.
  for (std::size_t i = 0; i < srm.indices.size(); ++i) {
    for (std::uint64_t e = neighbours.offsets[i]; e < neighbours.offsets[i + 1]; ++e) {
      const std::uint32_t j = neighbours.targets[e];
      if (j <= i) continue;  // each pair once
      const std::uint32_t a = result.label[i], b = result.label[j];
      if (a != b) result.edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(result.edges.begin(), result.edges.end());
  result.edges.erase(std::unique(result.edges.begin(), result.edges.end()), result.edges.end());
  return result;
}

}  // namespace internal
}  // namespace panicle3d::segmentation3d
