#include "panicle3d/segmentation3d/voting.h"

#include <algorithm>
#include <unordered_map>

#include <tbb/enumerable_thread_specific.h>

#include "panicle3d/core/error.h"

namespace panicle3d::segmentation3d {

namespace {
struct VoxelTally {
  std::int32_t score = 0, votes = 0;
};
}  // namespace

struct VoteAccumulator::PerThread {
  tbb::enumerable_thread_specific<std::unordered_map<std::uint64_t, VoxelTally>> tallies;
};

VoteAccumulator::VoteAccumulator() : per_thread_(new PerThread) {}
VoteAccumulator::~VoteAccumulator() = default;

void VoteAccumulator::AddView(const std::vector<surface::FirstHit>& hits, const cv::Mat& panicle_mask) {
  if (panicle_mask.type() != CV_8UC1 || !panicle_mask.isContinuous()) {
    ThrowInternalError("VoteAccumulator: the panicle mask must be a continuous CV_8UC1 image");
  }
  const std::uint64_t pixels = std::uint64_t(panicle_mask.total());
  const std::uint8_t* mask = panicle_mask.ptr<std::uint8_t>();
  auto& tallies = per_thread_->tallies.local();
  // Neighbouring pixels usually hit the same voxel (a voxel spans ~1.5-3 px): sum runs
  // before touching the map.
  std::uint64_t run_voxel = 0;
  std::int32_t run_score = 0, run_votes = 0;
  bool in_run = false;
  const auto close_run = [&] {
    VoxelTally& t = tallies[run_voxel];
    t.score += run_score;
    t.votes += run_votes;
  };
  for (const surface::FirstHit& hit : hits) {
    if (hit.pixel >= pixels) ThrowInternalError("VoteAccumulator: hit pixel {} outside the mask", hit.pixel);
    if (!in_run || hit.voxel != run_voxel) {
      if (in_run) close_run();
      run_voxel = hit.voxel;
      run_score = 0;
      run_votes = 0;
      in_run = true;
    }
    run_score += mask[hit.pixel] != 0 ? 1 : -1;
    ++run_votes;
  }
  if (in_run) close_run();
}

VoxelVotes VoteAccumulator::Tally(const std::vector<std::uint64_t>& srm_indices) const {
  VoxelVotes result;
  result.score.assign(srm_indices.size(), 0);
  result.votes.assign(srm_indices.size(), 0);
  for (const auto& tallies : per_thread_->tallies) {
    for (const auto& [voxel, tally] : tallies) {
      const auto it = std::lower_bound(srm_indices.begin(), srm_indices.end(), voxel);
      if (it == srm_indices.end() || *it != voxel) {
        ThrowInternalError("VoteAccumulator: first-hit voxel {} is not an SRM voxel", voxel);
      }
      const std::size_t row = std::size_t(it - srm_indices.begin());
      result.score[row] += tally.score;
      result.votes[row] += tally.votes;
    }
  }
  return result;
}

}  // namespace panicle3d::segmentation3d
