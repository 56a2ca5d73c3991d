#include "panicle3d/segmentation3d/voting.h"

#include <algorithm>
#include <unordered_map>

#include <tbb/enumerable_thread_specific.h>

#include "panicle3d/core/error.h"

namespace panicle3d::segmentation3d {

struct VoteAccumulator::PerThread {
  tbb::enumerable_thread_specific<std::unordered_map<std::uint64_t, std::int32_t>> scores;
};

VoteAccumulator::VoteAccumulator() : per_thread_(new PerThread) {}
VoteAccumulator::~VoteAccumulator() = default;

void VoteAccumulator::AddView(const std::vector<surface::FirstHit>& hits, const cv::Mat& panicle_mask) {
  if (panicle_mask.type() != CV_8UC1 || !panicle_mask.isContinuous()) {
    ThrowInternalError("VoteAccumulator: the panicle mask must be a continuous CV_8UC1 image");
  }
  const std::uint64_t pixels = std::uint64_t(panicle_mask.total());
  const std::uint8_t* mask = panicle_mask.ptr<std::uint8_t>();
  auto& scores = per_thread_->scores.local();
  // Neighbouring pixels usually hit the same voxel (a voxel spans ~1.5-3 px): sum runs
  // before touching the map.
  std::uint64_t run_voxel = 0;
  std::int32_t run_score = 0;
  bool in_run = false;
  for (const surface::FirstHit& hit : hits) {
    if (hit.pixel >= pixels) ThrowInternalError("VoteAccumulator: hit pixel {} outside the mask", hit.pixel);
    if (!in_run || hit.voxel != run_voxel) {
      if (in_run) scores[run_voxel] += run_score;
      run_voxel = hit.voxel;
      run_score = 0;
      in_run = true;
    }
    run_score += mask[hit.pixel] != 0 ? 1 : -1;
  }
  if (in_run) scores[run_voxel] += run_score;
}

std::vector<std::int32_t> VoteAccumulator::Scores(const std::vector<std::uint64_t>& srm_indices) const {
  std::vector<std::int32_t> result(srm_indices.size(), 0);
  for (const auto& scores : per_thread_->scores) {
    for (const auto& [voxel, score] : scores) {
      const auto it = std::lower_bound(srm_indices.begin(), srm_indices.end(), voxel);
      if (it == srm_indices.end() || *it != voxel) {
        ThrowInternalError("VoteAccumulator: first-hit voxel {} is not an SRM voxel", voxel);
      }
      result[std::size_t(it - srm_indices.begin())] += score;
    }
  }
  return result;
}

}  // namespace panicle3d::segmentation3d
