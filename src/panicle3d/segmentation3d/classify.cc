#include "panicle3d/segmentation3d/classify.h"

#include <cmath>

#include "panicle3d/core/error.h"

namespace panicle3d::segmentation3d {

void ClassifyOptions::Check() const {
  if (min_directions < 1 || min_directions > 6) {
    ThrowInputError("--min-directions {}: use 1 to 6 (of +-x, +-y, +-z)", min_directions);
  }
  if (internal_passes < 0) ThrowInputError("--internal-passes {}: use 0 (until stable) or more", internal_passes);
}

int DominantDirection(const Eigen::Vector3d& offset) {
  int axis = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::abs(offset[k]) > std::abs(offset[axis])) axis = k;
  }
  return 2 * axis + (offset[axis] < 0 ? 1 : 0);
}

Classification ClassifySupervoxels(const Supervoxels& supervoxels, const std::vector<std::uint32_t>& mask_point_count,
                                   const ClassifyOptions& options) {
  options.Check();
  const std::uint32_t n = supervoxels.Count();
  if (mask_point_count.size() != n) {
    ThrowInternalError("ClassifySupervoxels: {} mask counts for {} supervoxels", mask_point_count.size(), n);
  }
  Classification result;
  result.panicle.assign(n, 0);
  for (std::uint32_t s = 0; s < n; ++s) {
    if (mask_point_count[s] > 0) {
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
