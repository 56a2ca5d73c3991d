#pragma once
// Voxel-cloud connectivity segmentation (VCCS, Papon et al. 2013) of the SRM, spatial
// distance only (the paper's lambda = epsilon = 0: colour and normal importance 0).
//
// Two implementations of one algorithm:
// - kGrid (default, supervoxels_grid.cc): VCCS on the voxel grid itself, with PCL's
//   seeding (occupied cells of a seed_resolution lattice, nearest voxel, dropped when
//   fewer than 0.05 pi (seed/2)^2 / voxel^2 voxels lie within seed/2) and PCL's flow-
//   constrained expansion (int(1.8 seed / voxel) - 1 rounds; each supervoxel in label
//   order claims or steals 26-neighbours closer to its centroid; centroids updated after
//   each round). It differs from PCL on purpose in two places: a seed's first round
//   measures distances from the seed voxel (PCL 1.13 uses the origin, as its helper's
//   centroid is only set after round one), and voxels are visited in index order (PCL
//   iterates a std::set of pointers, hence its reported non-determinism). Linear in the
//   voxels and on flat arrays instead of PCL's octrees, so several times faster than PCL
//   (docs/benchmarks.md#supervoxels).
// - kPcl (supervoxels_pcl.cc): pcl::SupervoxelClustering, kept as the reference the
//   tests compare the grid version with. PCL stays inside that file.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "panicle3d/carving/occupancy.h"
#include "panicle3d/core/progress.h"
#include "panicle3d/segmentation3d/voxel_neighbours.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::segmentation3d {

enum class SupervoxelBackend { kGrid, kPcl };

struct SupervoxelOptions {
  SupervoxelBackend backend = SupervoxelBackend::kGrid;  // --vccs grid | pcl
  // PCL's voxel resolution; 0 (default) = the grid's voxel size, as the SRM is already a
  // voxel cloud.
  double voxel_resolution_mm = 0.0;
  // Seed spacing, i.e. the typical supervoxel diameter. The paper gives none; 6 mm keeps
  // the precision of smaller seeds at the recall of larger ones
  // (docs/benchmarks.md#supervoxels).
  double seed_resolution_mm = 6.0;
  void Declare(OptionSet& set);
  void Check() const;
  // Check() plus what depends on the SRM's grid (seed spacing >= voxel resolution, the grid
  // backend only at the grid's own voxel size); returns the voxel resolution used. `run`
  // calls it before its stages, ComputeSupervoxels again.
  double CheckForGrid(double grid_voxel_mm) const;
};

struct Supervoxels {
  // Supervoxel of every SRM voxel (aligned with Occupancy::indices), 0-based dense ids.
  std::vector<std::uint32_t> label;
  std::vector<Eigen::Vector3d> centroids;  // per supervoxel, mm
  // Adjacency (a < b, unique, ascending): supervoxels with 26-neighbouring voxels.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  std::uint32_t Count() const { return std::uint32_t(centroids.size()); }
};

// Throws InputError for an empty SRM. Voxels no seed reaches (e.g. tiny isolated blobs)
// join a labelled 26-neighbour or become supervoxels of their own, so every voxel has a
// label.
Supervoxels ComputeSupervoxels(const carving::Occupancy& srm, const SupervoxelOptions& options,
                               const ProgressCallback& progress = {});

namespace internal {
constexpr std::uint32_t kUnlabelled = 0;
// Raw clustering: one label per SRM voxel (aligned with srm.indices), 0 = unlabelled,
// any other value names a cluster.
std::vector<std::uint32_t> PclSupervoxelLabels(const carving::Occupancy& srm, double voxel_resolution_mm,
                                               double seed_resolution_mm);
std::vector<std::uint32_t> GridSupervoxelLabels(const carving::Occupancy& srm, const VoxelNeighbours& neighbours,
                                                double seed_resolution_mm);
// Dense ids, unlabelled voxels resolved, centroids and 26-neighbour adjacency.
Supervoxels FinishSupervoxels(const carving::Occupancy& srm, const VoxelNeighbours& neighbours,
                              const std::vector<std::uint32_t>& raw_labels);
}  // namespace internal

}  // namespace panicle3d::segmentation3d
