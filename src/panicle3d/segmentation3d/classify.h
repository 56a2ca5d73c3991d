#pragma once
// Supervoxel classification (paper section 2.8). Coarse: a supervoxel holding at least
// one mask point is panicle. Internal: a remaining supervoxel is panicle if its panicle
// neighbours lie in at least `min_directions` distinct directions, where the direction
// of a neighbour is the dominant axis, with sign, of the offset between the two
// centroids (one of +x, -x, +y, -y, +z, -z; ties go to the lower axis x < y < z).
// This recovers the panicle interior, which no camera sees and so holds no mask point.
#include <cstdint>
#include <vector>

#include "panicle3d/segmentation3d/supervoxels.h"

namespace panicle3d::segmentation3d {

struct ClassifyOptions {
  int min_directions = 3;  // paper: "three or more directions"
  // Repeat the internal rule until nothing changes (0 = as often as needed); the paper
  // applies it once (default 1).
  int internal_passes = 1;
  void Check() const;
};

struct Classification {
  std::vector<std::uint8_t> panicle;  // per supervoxel: 0 no, 1 coarse, 2 internal
  std::uint32_t coarse = 0, internal = 0;
};

// `mask_point_count[s]`: mask points (score > 0) in supervoxel s.
Classification ClassifySupervoxels(const Supervoxels& supervoxels, const std::vector<std::uint32_t>& mask_point_count,
                                   const ClassifyOptions& options = {});

// Index 0..5 of +x, -x, +y, -y, +z, -z for an offset (ties to the lower axis).
int DominantDirection(const Eigen::Vector3d& offset);

}  // namespace panicle3d::segmentation3d
