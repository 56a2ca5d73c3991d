#include "panicle3d/segmentation3d/panicle_segmentation.h"

#include "panicle3d/core/error.h"

namespace panicle3d::segmentation3d {

void PanicleSegmentationOptions::Declare(OptionSet& set) {
  supervoxels.Declare(set);
  classify.Declare(set);
}

void PanicleSegmentationOptions::Check() const {
  supervoxels.Check();
  classify.Check();
}

PanicleSegmentation SegmentPanicles(const carving::Occupancy& srm, const surface::SurfaceModel& ssrm,
                                    const VoxelVotes& votes, const PanicleSegmentationOptions& options,
                                    const ProgressCallback& progress) {
  options.Check();
  if (votes.score.size() != srm.indices.size() || votes.votes.size() != srm.indices.size()) {
    ThrowInternalError("SegmentPanicles: {} scores and {} vote counts for {} SRM voxels", votes.score.size(),
                       votes.votes.size(), srm.indices.size());
  }
  const Supervoxels supervoxels = ComputeSupervoxels(srm, options.supervoxels, progress);
  const SupervoxelVotes pooled = PoolVotes(supervoxels, votes);
  PanicleSegmentation result;
  for (const std::uint32_t count : pooled.mask_points) result.mask_points += count;
  const Classification classes = ClassifySupervoxels(supervoxels, pooled, options.classify);
  result.supervoxels = supervoxels.Count();
  result.coarse_supervoxels = classes.coarse;
  result.internal_supervoxels = classes.internal;
  result.srm_is_panicle.resize(srm.indices.size());
  for (std::size_t i = 0; i < srm.indices.size(); ++i) {
    result.srm_is_panicle[i] = classes.panicle[supervoxels.label[i]] != 0;
    if (result.srm_is_panicle[i]) result.pm_indices.push_back(srm.indices[i]);
  }
  // Both index lists are ascending: intersect by merging.
  std::size_t p = 0;
  for (std::size_t row = 0; row < ssrm.indices.size(); ++row) {
    while (p < result.pm_indices.size() && result.pm_indices[p] < ssrm.indices[row]) ++p;
    if (p < result.pm_indices.size() && result.pm_indices[p] == ssrm.indices[row]) result.spm_ssrm_rows.push_back(row);
  }
  return result;
}

}  // namespace panicle3d::segmentation3d
