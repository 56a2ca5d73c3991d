#pragma once
// The 3D panicle segmentation stage: votes -> mask points -> VCCS supervoxels ->
// coarse + internal classification -> panicle model (PM) and surface panicle model
// (SPM = PM intersected with the SSRM, with the SSRM's colours).
#include <cstdint>
#include <vector>

#include "panicle3d/carving/occupancy.h"
#include "panicle3d/core/progress.h"
#include "panicle3d/segmentation3d/classify.h"
#include "panicle3d/segmentation3d/supervoxels.h"
#include "panicle3d/segmentation3d/voxel_votes.h"
#include "panicle3d/surface/ssrm.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::segmentation3d {

struct PanicleSegmentationOptions {
  SupervoxelOptions supervoxels;  // VCCS, spatial importance only
  ClassifyOptions classify;       // majority coarse rule, >= 3 directions, one internal pass (paper)
  void Declare(OptionSet& set);
  void Check() const;
};

struct PanicleSegmentation {
  std::vector<std::uint8_t> srm_is_panicle;  // per SRM voxel: member of PM
  std::vector<std::uint64_t> pm_indices;     // PM, ascending grid indices
  std::vector<std::size_t> spm_ssrm_rows;    // SPM as rows of the SSRM arrays, ascending
  std::uint64_t mask_points = 0;
  std::uint32_t supervoxels = 0, coarse_supervoxels = 0, internal_supervoxels = 0;
};

// `votes`: per SRM voxel (VoteAccumulator::Tally()).
PanicleSegmentation SegmentPanicles(const carving::Occupancy& srm, const surface::SurfaceModel& ssrm,
                                    const VoxelVotes& votes, const PanicleSegmentationOptions& options = {},
                                    const ProgressCallback& progress = {});

}  // namespace panicle3d::segmentation3d
