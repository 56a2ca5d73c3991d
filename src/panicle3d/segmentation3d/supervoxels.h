#pragma once
// Voxel-cloud connectivity segmentation (VCCS, Papon et al. 2013) of the SRM with PCL's
// pcl::SupervoxelClustering, spatial distance only (the paper's lambda = epsilon = 0:
// colour and normal importance 0). PCL stays inside supervoxels_pcl.cc.
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "panicle3d/carving/occupancy.h"
#include "panicle3d/core/progress.h"

namespace panicle3d::segmentation3d {

struct SupervoxelOptions {
  // PCL's voxel resolution; 0 (default) = the grid's voxel size, as the SRM is already a
  // voxel cloud.
  double voxel_resolution_mm = 0.0;
  // Seed spacing, i.e. the typical supervoxel diameter. The paper gives none; 6 mm was
  // chosen by a sweep on simulated plants (bench/bench_segmentation3d.cc).
  double seed_resolution_mm = 6.0;
  void Check() const;
};

struct Supervoxels {
  // Supervoxel of every SRM voxel (aligned with Occupancy::indices), 0-based dense ids.
  std::vector<std::uint32_t> label;
  std::vector<Eigen::Vector3d> centroids;                      // per supervoxel, mm
  // Adjacency (a < b, unique, ascending): supervoxels with 26-neighbouring voxels.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  std::uint32_t Count() const { return std::uint32_t(centroids.size()); }
};

// Throws InputError for an empty SRM. SRM voxels PCL leaves unlabelled (isolated voxels
// no seed reaches) become supervoxels of their own, so every voxel has a label.
Supervoxels ComputeSupervoxels(const carving::Occupancy& srm, const SupervoxelOptions& options,
                               const ProgressCallback& progress = {});

}  // namespace panicle3d::segmentation3d
