#pragma once
// What voting (voting.h) leaves on each SRM voxel.
#include <cstdint>
#include <vector>

namespace panicle3d::segmentation3d {

// Per SRM voxel (aligned with the SRM's ascending indices): the summed votes (+1 panicle,
// -1 background pixel), and how many pixels voted, so panicle votes = (votes + score) / 2.
struct VoxelVotes {
  std::vector<std::int32_t> score;
  std::vector<std::int32_t> votes;
};

}  // namespace panicle3d::segmentation3d
