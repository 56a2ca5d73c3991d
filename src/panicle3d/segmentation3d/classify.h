#pragma once
// Supervoxel classification (paper section 2.8). Coarse: in the paper, a supervoxel holding
// at least one mask point is panicle; by default here, a supervoxel whose pooled votes are
// mostly panicle (CoarseRule). Internal: a remaining supervoxel is panicle if its panicle
// neighbours lie in at least `min_directions` distinct directions, where the direction
// of a neighbour is the dominant axis, with sign, of the offset between the two
// centroids (one of +x, -x, +y, -y, +z, -z; ties go to the lower axis x < y < z).
// This recovers the panicle interior, which no camera sees and so holds no mask point.
#include <cstdint>
#include <string>
#include <vector>

#include "panicle3d/segmentation3d/supervoxels.h"
#include "panicle3d/segmentation3d/voxel_votes.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::segmentation3d {

// Which supervoxels the coarse step makes panicle.
// - kMajority: the first-hit votes of all the supervoxel's voxels, pooled, are mostly
//   panicle: score sum > majority_margin x vote count (margin 0: more panicle than
//   background pixels). One mistaken mask point no longer claims a whole supervoxel, and
//   a panicle voxel outvoted in its own views is rescued by its neighbours.
// - kMaskPoint: the paper's rule, at least one mask point (voxel with score > 0).
// The majority is the default: it needs no tuned constant, scored best with truth masks and
// as well as tuned rules with the model (docs/benchmarks.md#coarse-rules-and-voting-threshold).
enum class CoarseRule { kMajority, kMaskPoint };

struct ClassifyOptions {
  CoarseRule coarse_rule = CoarseRule::kMajority;  // --coarse-rule majority | mask-point (paper)
  // kMajority: the vote balance a supervoxel needs, in (-1, 1); 0 = a strict majority.
  double majority_margin = 0.0;
  int min_directions = 3;  // paper: "three or more directions"
  // Repeat the internal rule until nothing changes (0 = as often as needed); the paper
  // applies it once (default 1).
  int internal_passes = 1;
  void Declare(OptionSet& set);
  void Check() const;
};

struct Classification {
  std::vector<std::uint8_t> panicle;  // per supervoxel: 0 no, 1 coarse, 2 internal
  std::uint32_t coarse = 0, internal = 0;
};

// Each supervoxel's votes, pooled over its voxels.
struct SupervoxelVotes {
  std::vector<std::uint32_t> mask_points;  // voxels with score > 0
  std::vector<std::int64_t> score;         // summed scores
  std::vector<std::int64_t> votes;         // pixels that voted
};
SupervoxelVotes PoolVotes(const Supervoxels& supervoxels, const VoxelVotes& votes);

Classification ClassifySupervoxels(const Supervoxels& supervoxels, const SupervoxelVotes& votes,
                                   const ClassifyOptions& options = {});

// Index 0..5 of +x, -x, +y, -y, +z, -z for an offset (ties to the lower axis).
int DominantDirection(const Eigen::Vector3d& offset);

}  // namespace panicle3d::segmentation3d
