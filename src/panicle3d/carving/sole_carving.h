#pragma once
// What each view carves on its own: the voxels that only that view rejects, every other
// view having them in its silhouette or not seeing them. Views that agree with each other
// each remove only a thin shell on their own, where the others' silhouettes are loose; a
// view that disagrees (a wrong capture angle, a moved camera or plant, a damaged image)
// alone removes parts of the plant that every other view keeps. Counted with the cell and
// voxel tests of CarveHierarchical, so the voxels no view rejects are exactly its SRM.
#include <cstdint>
#include <vector>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/sfs.h"
#include "panicle3d/core/progress.h"

namespace panicle3d::carving {

struct SoleCarving {
  std::vector<std::uint64_t> carved_alone;  // per view: voxels only it rejects
  std::uint64_t survivors = 0;              // voxels no view rejects (the SRM's size)
};

// Parallel over top-level cells (TBB); the counts do not depend on the thread count.
SoleCarving CountSoleCarving(const std::vector<CarvingView>& views, const SfsOptions& options,
                             const ProgressCallback& progress = {});

}  // namespace panicle3d::carving
