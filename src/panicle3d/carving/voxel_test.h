#pragma once
// The per-voxel test both carvers share: where a voxel centre lands in a view and whether
// that pixel is silhouette. Internal to carving/.
#include <cstdint>

#include <Eigen/Core>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/sfs.h"
#include "panicle3d/core/voxel_grid.h"

namespace panicle3d::carving {

// Camera-frame voxel centres of one view, computed the same way by both carvers so they
// agree voxel for voxel: (first + k step_k + j step_j) + i step_i.
struct GridInView {
  Eigen::Vector3d first, step_i, step_j, step_k;
  GridInView(const CarvingView& view, const VoxelGrid& grid)
      : first(view.ToCamera(grid.Centre(0, 0, 0))),
        step_i(view.rotation().col(0) * grid.voxel_mm),
        step_j(view.rotation().col(1) * grid.voxel_mm),
        step_k(view.rotation().col(2) * grid.voxel_mm) {}
  Eigen::Vector3d RowStart(int j, int k) const {
    Eigen::Vector3d start = first + step_k * double(k);
    start += step_j * double(j);
    return start;
  }
  Eigen::Vector3d At(const Eigen::Vector3d& row_start, int i) const { return row_start + step_i * double(i); }
};

// Does a voxel centre at camera-frame position `q` survive this view?
inline bool Survives(const CarvingView& view, const Eigen::Vector3d& q, bool outside_image_carves) {
  int u, v;
  if (!view.PixelOfCameraPoint(q, &u, &v) || !view.InImage(u, v)) return !outside_image_carves;
  return view.IsForeground(u, v);
}

// Keeps, in order, the voxels (i[a], j[a], k[a]), a < n, whose centres survive `view`
// and returns how many; i, j and k must be readable up to n rounded up to a multiple of 4.
// With `simd` where SimdVoxelTestAvailable() (sfs.h), four voxels at a time with the same
// IEEE operations in the same order as Survives (no FMA), so the answer is the same bit
// for bit: the leaves' voxel tests are most of the hierarchical carver's time, and the
// dense reference keeps the scalar test.
int KeepSurvivors(const CarvingView& view, const GridInView& in_view, bool outside_image_carves, bool simd,
                  std::int32_t* i, std::int32_t* j, std::int32_t* k, int n);

}  // namespace panicle3d::carving
