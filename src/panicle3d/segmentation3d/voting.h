#pragma once
// Presegmentation by voting (paper section 2.8): every SRM voxel starts at score 0; each
// silhouette pixel of each voting view adds +1 to its first-hit voxel if the pixel is
// panicle in that view's 2D mask and -1 otherwise. Mask points are voxels with score > 0.
// Votes reuse the reconstruction's first hits (surface::FirstHit), never re-tracing rays.
// Besides the score, each voxel counts the pixels that voted on it, so that a supervoxel's
// votes can be pooled (classify.h, the majority rule).
#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "panicle3d/segmentation3d/voxel_votes.h"
#include "panicle3d/surface/ssrm.h"

namespace panicle3d::segmentation3d {

// Thread-safe accumulator: views may be added concurrently (as Reconstruct's first-hit
// callback calls it, before the SRM is returned); per-thread integer sums make the result
// independent of the order.
class VoteAccumulator {
 public:
  VoteAccumulator();
  ~VoteAccumulator();

  // `panicle_mask`: CV_8UC1 at the resolution of the hits' pixel indices (non-zero =
  // panicle).
  void AddView(const std::vector<surface::FirstHit>& hits, const cv::Mat& panicle_mask);

  // Scores and vote counts per SRM voxel, aligned with `srm_indices` (ascending). Throws
  // InternalError if a voted voxel is not an SRM voxel.
  VoxelVotes Tally(const std::vector<std::uint64_t>& srm_indices) const;

 private:
  struct PerThread;
  std::unique_ptr<PerThread> per_thread_;
};

}  // namespace panicle3d::segmentation3d
