#pragma once
// The per-voxel test both carvers share: where a voxel centre lands in a view and whether
// that pixel is silhouette. Internal to carving/.
#include <cstdint>

#include <Eigen/Core>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/sfs.h"
#include "panicle3d/core/voxel_grid.h"

namespace panicle3d::carving {

// Single-precision shortcut of the voxel test, per view. The SIMD kernels project
// a voxel in float relative to a nearby anchor voxel; where the float pixel coordinates
// are more than `margin_u` / `margin_v` from a pixel border (and the voxel is in front,
// within 1.25 image half-diagonals of the optical axis and near the anchor, the conditions
// the bound assumes), the pixel is provably the one the double-precision Survives finds,
// so the answer is the same bit for bit. Lanes within a margin of a border in one
// coordinate only (and meeting those conditions) are decided when both pixels they may be
// agree; other lanes run Survives. The margins are twice an a-priori rounding-error bound
// (see MakeSinglePrecisionFilter).
struct SinglePrecisionFilter {
  bool usable = false;               // false: every lane runs the double-precision test
  float min_depth_mm = 0;            // lanes nearer the camera plane than this are unsure
  float max_r2 = 0;                  // ... and lanes whose normalised radius^2 exceeds this
  int max_offset = 0;                // ... and lanes more voxels than this from the anchor on an axis
  float margin_u = 0, margin_v = 0;  // px
};

// Camera-frame voxel centres of one view, computed the same way by both carvers so they
// agree voxel for voxel: (first + k step_k + j step_j) + i step_i.
struct GridInView {
  Eigen::Vector3d first, step_i, step_j, step_k;
  SinglePrecisionFilter filter;
  // margin_scale multiplies the filter's margins; tests pass 0 to show that without them
  // the shortcut would disagree with Survives.
  GridInView(const CarvingView& view, const VoxelGrid& grid, double margin_scale = 1.0);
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

// Pixel bounding box [*x0, *x1] x [*y0, *y1] of the eight points q0 + {0, ex} + {0, ey} +
// {0, ez} (camera frame), projected in single precision eight at a time where the CPU has
// AVX2 and FMA. The box's edges are moved out by twice an a-priori bound on the float
// rounding (plus 0.01 px for the double reference's), so it contains the double-precision
// one. False (nothing written) without AVX2, when a point is not in front
// of the camera by 1e-4 of the points' magnitude, or when a pixel coordinate is not finite
// or beyond 1e7: the caller then projects in double.
bool ProjectedCornerBounds(const Camera& camera, const Eigen::Vector3d& q0, const Eigen::Vector3d& ex,
                           const Eigen::Vector3d& ey, const Eigen::Vector3d& ez, double* x0, double* y0, double* x1,
                           double* y1);

// Bounds on OpenCV's distortion over normalised radius^2 <= r2: the radial terms'
// absolute value and derivative sums, |distorted point| (magnitude), and a Lipschitz
// constant of the map (used by both single-precision error bounds).
struct DistortionBound {
  double k_abs, k_derivative, magnitude, lipschitz;
};
DistortionBound BoundDistortion(const Camera& c, double r2);

// How far the SIMD kernels' single-precision distortion (float coefficients, FMA) of a
// float point of normalised radius at most rho can be from Camera::Distort of that point,
// per coordinate: 8u (A + rho K'), u = 2^-24, A = bound.magnitude, K' = bound.k_derivative
// of BoundDistortion(camera, rho^2). MakeSinglePrecisionFilter's margins rest on it.
double FloatDistortionRounding(const DistortionBound& bound, double rho);

// The distortion of the float normalised points (x[a], y[a]), a < n (a multiple of 16),
// by `kernel`'s vector form exactly as the kernel evaluates it (r^2 included), for tests
// to hold it to Camera::Distort. False, with nothing written, for the scalar kernel or
// one the CPU lacks.
bool DistortAsKernel(VoxelTestKernel kernel, const Camera& camera, const float* x, const float* y, int n, float* dx,
                     float* dy);

// How many lanes a KeepSurvivors call tested, and how many of them by the exact
// double-precision test (the single-precision shortcut decides the rest).
struct VoxelTestStats {
  std::int64_t lanes = 0, exact_lanes = 0;
  std::int64_t two_pixel_lanes = 0;               // unsure lanes decided by the two pixels they may be
  std::int64_t avx2_lanes = 0, avx512_lanes = 0;  // lanes given to the eight- / sixteen-wide kernel
};

// Keeps, in order, the voxels (i[a], j[a], k[a]), a < n, whose centres survive `view`
// and returns how many. Coordinates are grid indices (>= 0, < 2^30). i, j and k must be
// readable and writable up to n rounded up to a multiple of 16; entries past the result
// are clobbered. `kernel` (sfs.h) picks the test: the SIMD ones, where the CPU has them and
// in_view.filter is usable, run eight or sixteen voxels at a time through the filter (the
// same answer as Survives bit for bit; others, and the lanes the filter is unsure of, take
// Survives): the leaves' voxel tests are most of the hierarchical carver's time, and the
// dense reference keeps the scalar test. The shortcut is for leaves: voxels within
// filter.max_offset of the first one; the others take the exact test. near_first promises
// that every voxel is within filter.max_offset of the first on each axis (a leaf of at most
// max_offset + 1 voxels a side), which spares the kernel that check per lane; a false
// promise would run the shortcut outside its error bound (debug builds check it).
int KeepSurvivors(const CarvingView& view, const GridInView& in_view, bool outside_image_carves, VoxelTestKernel kernel,
                  std::int32_t* i, std::int32_t* j, std::int32_t* k, int n, VoxelTestStats* stats = nullptr,
                  bool near_first = false);

}  // namespace panicle3d::carving
