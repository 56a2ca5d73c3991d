#pragma once
// The steps of ColourSurface (ssrm.h), in the order it runs them. Internal to surface/
// and its tests.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/occupancy.h"
#include "panicle3d/core/camera.h"
#include "panicle3d/surface/ssrm.h"

namespace panicle3d::surface {

// Throws InternalError unless there is one colour list per view, matching its silhouette,
// and all views share one camera; InputError when a camera is inside the grid.
void CheckViews(const std::vector<carving::CarvingView>& views, const std::vector<std::vector<Rgb>>& colours,
                const carving::Occupancy& srm);

// Occupied voxels with an empty (or outside-grid) face neighbour: only they can be a
// ray's first occupied voxel. Bit 2a of empty_faces: the -axis a neighbour is empty, bit
// 2a + 1: the +axis a one.
struct SurfaceCandidate {
  Eigen::Vector3i voxel;
  std::uint8_t empty_faces;
};
struct SurfaceCandidates {
  std::vector<SurfaceCandidate> voxels;
  std::vector<std::uint64_t> indices;  // VoxelGrid::Index of each, ascending
};
SurfaceCandidates FindSurfaceCandidates(const carving::Occupancy& srm);

// Entry distance of the ray into the box [lo, hi], or +inf if it misses (t > 0 only).
inline double RayBoxEntry(const Eigen::Vector3d& origin, const Eigen::Vector3d& inverse_direction,
                          const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  double t_enter = 0, t_exit = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    double t0 = (lo[a] - origin[a]) * inverse_direction[a];
    double t1 = (hi[a] - origin[a]) * inverse_direction[a];
    if (std::isnan(t0) || std::isnan(t1)) {
      // Direction parallel to this slab's planes with the origin on one of them.
      if (origin[a] < lo[a] || origin[a] > hi[a]) return std::numeric_limits<double>::infinity();
      continue;
    }
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
  }
  return t_enter <= t_exit ? t_enter : std::numeric_limits<double>::infinity();
}

// A closed interval.
struct Interval {
  double lo, hi;
};

// Upper bounds of |dD/dn| entrywise for the distortion D of Camera::Distort over the
// normalised rectangle x * y (the Jacobian is symmetric, so xy serves both off-diagonal
// entries). By the mean value theorem, for n, c in the rectangle
// |D_x(n) - D_x(c)| <= xx |n_x - c_x| + xy |n_y - c_y| and likewise for y.
struct JacobianBound {
  double xx = 0, xy = 0, yy = 0;
};
JacobianBound BoundDistortionJacobian(const Camera& c, Interval x, Interval y);

// The normalised coordinates (x, y) with direction (x, y, 1) of every pixel in `region`,
// as Camera::Unproject gives them (the rays the DDA reference marches), with what the
// footprint bound needs: their bounding rectangle and how far Distort(Undistort(p)) can
// be from p in pixels (Undistort is iterative).
struct RayTable {
  cv::Rect region;
  std::vector<Eigen::Vector2d> normalised;  // row-major over region
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;    // bounding rectangle of the finite entries
  double residual_u = 0, residual_v = 0;    // max |pixel - Project(ray)| over the table
  JacobianBound jacobian;                   // over the bounding rectangle
};
RayTable MakeRayTable(const Camera& camera, const cv::Rect& region);

// The union of the views' foreground boxes: the camera is fixed, so one ray table over
// it serves all views.
cv::Rect UnionOfBoxes(const std::vector<carving::CarvingView>& views);

// What splatting needs of one view: its foreground box, the camera centre and the
// rotation to the plant frame, and the camera-frame offsets of a voxel's corners from its
// centre (corner k: +h on axis a where bit a of k is set, else -h).
struct ViewGeometry {
  cv::Rect box;
  int box_u1 = 0, box_v1 = 0;  // last column and row of the box
  Eigen::Vector3d centre;      // camera centre, plant frame
  Eigen::Matrix3d plant_from_camera;
  std::array<Eigen::Vector3d, 8> corner_offset;
};
ViewGeometry MakeViewGeometry(const carving::CarvingView& view, double voxel_mm);

// Inclusive pixel rectangle of the rays that may hit a voxel.
struct Footprint {
  int u0, u1, v0, v1;
};

// A rectangle of box pixels containing every pixel of the ray table whose ray meets the
// voxel with camera-frame centre `q`; false when there is none. A voxel straddling the
// camera plane gets the whole box.
bool VoxelFootprint(const ViewGeometry& view, const RayTable& rays, const Camera& camera, const Eigen::Vector3d& q,
                    Footprint* footprint);

// Whether the voxel [lo, hi] has an empty face neighbour on a face the camera centre
// sees (strictly in front of that face's plane): only through such a face can a ray
// enter it first.
inline bool FacesCamera(std::uint8_t empty_faces, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                        const Eigen::Vector3d& centre) {
  bool facing = false;
  for (int a = 0; a < 3 && !facing; ++a) {
    facing =
        ((empty_faces >> (2 * a)) & 1 && centre[a] < lo[a]) || ((empty_faces >> (2 * a + 1)) & 1 && centre[a] > hi[a]);
  }
  return facing;
}

// One view's silhouette pixels as a depth buffer: the silhouette as bits over the box
// (rows of `words` 64-bit words) with the raster rank of each word's first pixel, so that
// the buffer holds silhouette pixels only (boxes are mostly background) and is indexed
// like the view's colours; each entry keeps its ray next to its nearest hit (one cache
// line fetch per pixel, not two). The buffers are reused from view to view.
struct PixelRay {
  Eigen::Vector3d inverse_direction;  // plant frame
  double t;                           // nearest entry distance so far
  std::int32_t slot;                  // its candidate, or -1
};
struct SilhouetteRays {
  int words = 0;                    // per box row
  std::vector<std::uint64_t> bits;  // box rows of `words` words
  std::vector<std::uint32_t> rank;  // silhouette pixels before each word
  std::vector<PixelRay> depth;      // per silhouette pixel, raster order
};
// Fills `out` for `view` from the ray table (which must cover the view's box) with no hit
// yet; returns the number of silhouette pixels.
std::uint32_t LoadSilhouetteRays(const carving::CarvingView& view, const ViewGeometry& geometry, const RayTable& rays,
                                 SilhouetteRays* out);

// Intersects every candidate facing the view with the rays of its footprint, keeping per
// pixel the nearest entry (on a tie the earlier candidate).
void SplatCandidates(const carving::CarvingView& view, const ViewGeometry& geometry, const RayTable& rays,
                     const VoxelGrid& grid, const std::vector<SurfaceCandidate>& candidates,
                     SilhouetteRays* silhouette);

// Per candidate: colour sums, sample and view counts, as plain integers per worker thread
// (merged at the end, instead of contended atomics and a per-view sort of the hit voxels).
struct ColourTally {
  std::vector<std::uint32_t> sums;      // 4 per candidate: red, green, blue, samples
  std::vector<std::uint32_t> seen;      // views in which the candidate was hit
  std::vector<std::int32_t> last_view;  // the last of them
  explicit ColourTally(std::size_t candidates = 0)
      : sums(4 * candidates, 0), seen(candidates, 0), last_view(candidates, -1) {}
};
// Adds view `view`'s first hits (depth, indexed like `colours`) to the tally.
void TallyFirstHits(const std::vector<PixelRay>& depth, const std::vector<Rgb>& colours, int view, ColourTally* tally);

// The view's first hits in raster order, pixels indexed at the image width.
std::vector<FirstHit> FirstHitsOfView(const SilhouetteRays& silhouette, const cv::Rect& box, int image_width,
                                      const std::vector<std::uint64_t>& candidate_indices);

// Appends to `model` every candidate with a sample: its index, the rounded mean colour,
// its samples and its views (saturated at 65535).
void AppendMeanColours(const ColourTally& total, const std::vector<std::uint64_t>& candidate_indices,
                       SurfaceModel* model);

}  // namespace panicle3d::surface
