#pragma once
// Surface shoot rice model (paper section 2.6): for every silhouette pixel of every view,
// the first occupied SRM voxel along the pixel's viewing ray (through the pixel centre)
// receives the pixel's colour; a surface voxel's colour is the mean of its samples.
//
// Visibility is computed by per-view depth-buffer splatting, exactly equivalent to
// marching each pixel ray through the occupancy (tests compare it with
// ColourSurfaceByDda): a ray's first occupied voxel is the one it enters first, and it
// enters it through a face whose neighbour is empty and faces the camera, so only such
// voxels are splatted; each is intersected (slab test) with the rays of the silhouette
// pixels in a rectangle that provably contains every pixel whose ray meets the voxel
// (from the bounding rectangle of its projected corners in undistorted coordinates and a
// bound on the lens distortion's Jacobian), keeping the smallest entry distance per
// pixel (ties: smallest voxel index).
//
// Sampling: one ray per pixel centre. A voxel of edge s at depth z projects to a region
// containing a disc of diameter f*s/z pixels (the projection of its inscribed ball), and
// every disc of diameter >= sqrt(2) px contains a pixel centre; so every unoccluded
// surface voxel facing a camera is hit when f*s/z_max >= sqrt(2) for the image's focal
// length f (after decode reduction). ChooseDecodeReduction picks the largest reduction
// meeting that bound.
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include <opencv2/core.hpp>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/occupancy.h"
#include "panicle3d/core/progress.h"

namespace panicle3d::surface {

using Rgb = std::array<std::uint8_t, 3>;

// Colours (red, green, blue) of the silhouette pixels of `view` in raster order inside
// view.box(), taken from the 8-bit BGR image at the view's resolution.
std::vector<Rgb> SilhouetteColours(const carving::CarvingView& view, const cv::Mat& bgr);

struct FirstHit {
  std::uint32_t pixel = 0;  // v * width + u at the view's resolution
  std::uint64_t voxel = 0;  // VoxelGrid::Index of the first occupied voxel on its ray
};
// Called once per view (concurrently, from worker threads) with that view's first hits
// in raster order: what later stages (panicle voting) need, without recomputing
// visibility.
using FirstHitCallback = std::function<void(int view, const std::vector<FirstHit>& hits)>;

struct SurfaceModel {
  VoxelGrid grid;
  std::vector<std::uint64_t> indices;  // ascending
  std::vector<Rgb> colours;            // mean colour of the samples, rounded
  std::vector<std::uint32_t> samples;  // pixels that saw the voxel first
  std::vector<std::uint16_t> views;    // views in which it is some pixel's first hit
  // Per view: silhouette pixels whose ray meets no SRM voxel, the part of the silhouette
  // the carved model does not explain (the view-consistency check reads it).
  std::vector<std::uint64_t> unexplained_pixels;
};

// All views must share one camera (one rig, one decode reduction); `colours[v]` comes
// from SilhouetteColours(views[v], ...). The camera must be outside the grid.
SurfaceModel ColourSurface(const std::vector<carving::CarvingView>& views, const std::vector<std::vector<Rgb>>& colours,
                           const carving::Occupancy& srm, const FirstHitCallback& on_view_hits = {},
                           const ProgressCallback& progress = {});

// Reference for tests: the same model by marching every silhouette pixel's ray through
// the occupancy (3D DDA, Amanatides & Woo). Slow; small grids only.
SurfaceModel ColourSurfaceByDda(const std::vector<carving::CarvingView>& views,
                                const std::vector<std::vector<Rgb>>& colours, const carving::Occupancy& srm);

// First occupied voxel of the ray origin + t * direction (t > 0) by 3D DDA; false if none.
bool FirstOccupiedVoxel(const carving::BrickOccupancy& occupancy, const Eigen::Vector3d& origin,
                        const Eigen::Vector3d& direction, Eigen::Vector3i* voxel);

// Largest reduction in {1, 2, 4, 8} at which a voxel of `voxel_mm` at depth `max_depth_mm`
// still spans >= sqrt(2) pixels for focal length `focal_px` (full resolution); 1 if
// even full resolution does not.
int ChooseDecodeReduction(double focal_px, double voxel_mm, double max_depth_mm);

}  // namespace panicle3d::surface
