#include "panicle3d/segmentation3d/classify.h"

#include <cmath>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"

namespace panicle3d::segmentation3d {

void ClassifyOptions::Declare(OptionSet& set) {
  set.Enum("coarse_rule", &coarse_rule, {{CoarseRule::kMajority, "majority"}, {CoarseRule::kMaskPoint, "mask-point"}},
           "coarse step: majority (a supervoxel's pooled votes are mostly panicle) or mask-point (the paper's: any "
           "voxel with score > 0)");
  set.Number("majority_margin", &majority_margin, "majority rule: score sum > margin x votes (0: a strict majority)")
      .Min(-1, true)
      .Max(1, true);
  set.Int("min_directions", &min_directions, "internal rule: panicle neighbours in at least this many of +-x +-y +-z")
      .Range(1, 6);
  set.Int("internal_passes", &internal_passes, "internal rule passes (0: until stable; the paper: 1)").Min(0);
}

void ClassifyOptions::Check() const { CheckDeclaredRanges(*this); }

int DominantDirection(const Eigen::Vector3d& offset) {
  int axis = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::abs(offset[k]) > std::abs(offset[axis])) axis = k;
  }
  return 2 * axis + (offset[axis] < 0 ? 1 : 0);
}

SupervoxelVotes PoolVotes(const Supervoxels& supervoxels, const VoxelVotes& votes) {
  const std::size_t voxels = supervoxels.label.size();
  if (votes.score.size() != voxels || votes.votes.size() != voxels) {
    ThrowInternalError("PoolVotes: {} scores and {} vote counts for {} voxels", votes.score.size(), votes.votes.size(),
                       voxels);
  }
  SupervoxelVotes pooled;
  pooled.mask_points.assign(supervoxels.Count(), 0);
  pooled.score.assign(supervoxels.Count(), 0);
  pooled.votes.assign(supervoxels.Count(), 0);
  for (std::size_t i = 0; i < voxels; ++i) {
    const std::uint32_t s = supervoxels.label[i];
    pooled.mask_points[s] += votes.score[i] > 0;
    pooled.score[s] += votes.score[i];
    pooled.votes[s] += votes.votes[i];
  }
  return pooled;
}

Classification ClassifySupervoxels(const Supervoxels& supervoxels, const SupervoxelVotes& votes,
                                   const ClassifyOptions& options) {
  options.Check();
  const std::uint32_t n = supervoxels.Count();
  if (votes.mask_points.size() != n || votes.score.size() != n || votes.votes.size() != n) {
    ThrowInternalError("ClassifySupervoxels: votes of {} supervoxels for {}", votes.mask_points.size(), n);
  }
  Classification result;
  result.panicle.assign(n, 0);
  for (std::uint32_t s = 0; s < n; ++s) {
    const bool coarse = options.coarse_rule == CoarseRule::kMaskPoint
                            ? votes.mask_points[s] > 0
                            : double(votes.score[s]) > options.majority_margin * double(votes.votes[s]);
    if (coarse) {
      result.panicle[s] = 1;
      ++result.coarse;
    }
  }
  std::vector<std::vector<std::uint32_t>> neighbours(n);
  for (const auto& [a, b] : supervoxels.edges) {
    neighbours[a].push_back(b);
    neighbours[b].push_back(a);
  }
  for (int pass = 0; options.internal_passes == 0 || pass < options.internal_passes; ++pass) {
    // Decide a whole pass against the previous state, so the result does not depend on
    // the order supervoxels are visited in.
    std::vector<std::uint32_t> promoted;
    for (std::uint32_t s = 0; s < n; ++s) {
      if (result.panicle[s]) continue;
      unsigned directions = 0;
      for (std::uint32_t t : neighbours[s]) {
        if (result.panicle[t]) {
          directions |= 1u << DominantDirection(supervoxels.centroids[t] - supervoxels.centroids[s]);
        }
      }
      int distinct = 0;
      for (unsigned bits = directions; bits; bits &= bits - 1) ++distinct;
      if (distinct >= options.min_directions) promoted.push_back(s);
    }
    for (std::uint32_t s : promoted) result.panicle[s] = 2;
    result.internal += std::uint32_t(promoted.size());
    if (promoted.empty()) break;
  }
  return result;
}

}  // namespace panicle3d::segmentation3d
