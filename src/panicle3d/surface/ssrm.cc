#include "panicle3d/surface/ssrm.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <memory>

#include <tbb/parallel_for.h>

#include "panicle3d/core/error.h"

namespace panicle3d::surface {

using carving::BrickOccupancy;
using carving::CarvingView;
using carving::Occupancy;

void SsrmOptions::Check() const {
  if (!(footprint_scale >= 1.0) || !std::isfinite(footprint_scale)) {
    ThrowInputError("SSRM footprint scale {} must be >= 1", footprint_scale);
  }
  if (!(footprint_pad_px >= 0) || !std::isfinite(footprint_pad_px)) {
    ThrowInputError("SSRM footprint padding {} must be >= 0", footprint_pad_px);
  }
}

std::vector<Rgb> SilhouetteColours(const CarvingView& view, const cv::Mat& bgr) {
  if (bgr.type() != CV_8UC3 || bgr.cols != view.camera().width || bgr.rows != view.camera().height) {
    ThrowInputError("{}: the image is {}x{} but the view expects {}x{}", view.name(), bgr.cols, bgr.rows,
                    view.camera().width, view.camera().height);
  }
  std::vector<Rgb> out;
  out.reserve(view.foreground_pixels());
  const cv::Rect& box = view.box();
  for (int y = 0; y < box.height; ++y) {
    const std::uint8_t* m = view.mask_crop().ptr<std::uint8_t>(y);
    const std::uint8_t* p = bgr.ptr<std::uint8_t>(y + box.y) + 3 * box.x;
    for (int x = 0; x < box.width; ++x) {
      if (m[x]) out.push_back({p[3 * x + 2], p[3 * x + 1], p[3 * x]});
    }
  }
  return out;
}

int ChooseDecodeReduction(double focal_px, double voxel_mm, double max_depth_mm) {
  int best = 1;
  for (const int r : {2, 4, 8}) {
    if (focal_px / r * voxel_mm / max_depth_mm >= std::sqrt(2.0)) best = r;
  }
  return best;
}

namespace {

Eigen::Vector3d CameraCentreInPlant(const CarvingView& view) {
  return -(view.rotation().transpose() * view.translation());
}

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

struct Candidate {
  Eigen::Vector3i voxel;
  std::uint8_t empty_faces;  // bit 2a: -axis a face has an empty neighbour, bit 2a+1: +axis a
};

void CheckViews(const std::vector<CarvingView>& views, const std::vector<std::vector<Rgb>>& colours,
                const Occupancy& srm) {
  if (views.size() != colours.size()) ThrowInternalError("ColourSurface: one colour list per view expected");
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (colours[v].size() != views[v].foreground_pixels()) {
      ThrowInternalError("ColourSurface: colour list of {} does not match its silhouette", views[v].name());
    }
    const Camera& a = views[v].camera();
    const Camera& b = views[0].camera();
    if (a.width != b.width || a.height != b.height || a.fx != b.fx || a.fy != b.fy || a.cx != b.cx || a.cy != b.cy ||
        a.k1 != b.k1 || a.k2 != b.k2 || a.p1 != b.p1 || a.p2 != b.p2 || a.k3 != b.k3) {
      ThrowInternalError("ColourSurface: all views must share one camera");
    }
    const Eigen::Vector3i c = srm.grid.VoxelOf(CameraCentreInPlant(views[v]));
    if (srm.grid.Contains(c)) ThrowInputError("{}: the camera is inside the voxel grid; check the rig and the grid", views[v].name());
  }
}

}  // namespace

SurfaceModel ColourSurface(const std::vector<CarvingView>& views, const std::vector<std::vector<Rgb>>& colours,
                           const Occupancy& srm, const SsrmOptions& options, const FirstHitCallback& on_view_hits,
                           const ProgressCallback& progress) {
  options.Check();
  CheckViews(views, colours, srm);
  const VoxelGrid& g = srm.grid;
  SurfaceModel model;
  model.grid = g;
  if (views.empty() || srm.indices.empty()) return model;

  // Surface candidates: occupied voxels with an empty (or outside-grid) face neighbour.
  const BrickOccupancy occupancy(srm);
  std::vector<std::uint8_t> faces(srm.indices.size());
  tbb::parallel_for(std::size_t(0), srm.indices.size(), [&](std::size_t n) {
    const Eigen::Vector3i v = g.Coordinates(srm.indices[n]);
    std::uint8_t bits = 0;
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3i lo = v, hi = v;
      --lo[a];
      ++hi[a];
      if (!occupancy.Occupied(lo.x(), lo.y(), lo.z())) bits |= std::uint8_t(1u << (2 * a));
      if (!occupancy.Occupied(hi.x(), hi.y(), hi.z())) bits |= std::uint8_t(1u << (2 * a + 1));
    }
    faces[n] = bits;
  });
  std::vector<Candidate> candidates;
  std::vector<std::uint64_t> candidate_index;
  for (std::size_t n = 0; n < srm.indices.size(); ++n) {
    if (faces[n]) {
      candidates.push_back({g.Coordinates(srm.indices[n]), faces[n]});
      candidate_index.push_back(srm.indices[n]);
    }
  }
  std::vector<std::uint8_t>().swap(faces);

  // Normalised ray directions of every pixel in the union of the silhouette boxes: the
  // camera is fixed, so one table serves all views.
  const Camera& camera = views[0].camera();
  cv::Rect region;
  for (const CarvingView& view : views) region |= view.box();
  std::vector<Eigen::Vector2d> normalised(std::size_t(region.area()));
  tbb::parallel_for(0, region.height, [&](int y) {
    for (int x = 0; x < region.width; ++x) {
      const Eigen::Vector3d d = camera.Unproject({double(x + region.x), double(y + region.y)});
      normalised[std::size_t(y) * region.width + x] = d.head<2>();
    }
  });

  const std::size_t n = candidates.size();
  std::unique_ptr<std::atomic<std::uint32_t>[]> sums(new std::atomic<std::uint32_t>[4 * n]());
  std::unique_ptr<std::atomic<std::uint32_t>[]> seen(new std::atomic<std::uint32_t>[n]());
  const double half_diagonal = 0.5 * std::sqrt(3.0) * g.voxel_mm;
  const double focal = std::max(camera.fx, camera.fy);
  std::atomic<std::size_t> done{0};

  tbb::parallel_for(0, int(views.size()), 1, [&](int vi) {
    const CarvingView& view = views[vi];
    const cv::Rect& box = view.box();
    const Eigen::Vector3d centre = CameraCentreInPlant(view);
    const Eigen::Matrix3d plant_from_camera = view.rotation().transpose();
    std::vector<std::int32_t> slot(std::size_t(box.area()), -1);
    std::vector<double> best(std::size_t(box.area()), std::numeric_limits<double>::infinity());
    for (std::size_t c = 0; c < n; ++c) {
      const Candidate& cand = candidates[c];
      const Eigen::Vector3d lo = g.origin_mm + cand.voxel.cast<double>() * g.voxel_mm;
      const Eigen::Vector3d hi = lo.array() + g.voxel_mm;
      bool facing = false;
      for (int a = 0; a < 3 && !facing; ++a) {
        facing = ((cand.empty_faces >> (2 * a)) & 1 && centre[a] < lo[a]) ||
                 ((cand.empty_faces >> (2 * a + 1)) & 1 && centre[a] > hi[a]);
      }
      if (!facing) continue;
      const Eigen::Vector3d q = view.ToCamera(0.5 * (lo + hi));
      if (q.z() <= half_diagonal) continue;
      const Eigen::Vector2d p = camera.Project(q);
      const double r = options.footprint_scale * focal * half_diagonal / (q.z() - half_diagonal) +
                       options.footprint_pad_px;
      if (!(std::isfinite(p.x()) && std::isfinite(p.y()))) continue;
      const int u0 = std::max(int(std::floor(std::max(p.x() - r, -1.0) + 0.5)), box.x);
      const int u1 = std::min(int(std::floor(std::min(p.x() + r, double(box.x + box.width)) + 0.5)),
                              box.x + box.width - 1);
      const int v0 = std::max(int(std::floor(std::max(p.y() - r, -1.0) + 0.5)), box.y);
      const int v1 = std::min(int(std::floor(std::min(p.y() + r, double(box.y + box.height)) + 0.5)),
                              box.y + box.height - 1);
      for (int v = v0; v <= v1; ++v) {
        const std::uint8_t* mask_row = view.mask_crop().ptr<std::uint8_t>(v - box.y);
        for (int u = u0; u <= u1; ++u) {
          if (!mask_row[u - box.x]) continue;
          const Eigen::Vector2d& xy = normalised[std::size_t(v - region.y) * region.width + (u - region.x)];
          const Eigen::Vector3d d = plant_from_camera * Eigen::Vector3d(xy.x(), xy.y(), 1.0);
          const double t = RayBoxEntry(centre, d.cwiseInverse(), lo, hi);
          const std::size_t at = std::size_t(v - box.y) * box.width + (u - box.x);
          if (t < best[at]) {  // strict: on a tie the earlier (smaller index) voxel stays
            best[at] = t;
            slot[at] = std::int32_t(c);
          }
        }
      }
    }
    std::vector<std::uint32_t> hit_slots;
    std::vector<FirstHit> hits;
    std::size_t k = 0;
    for (int y = 0; y < box.height; ++y) {
      const std::uint8_t* mask_row = view.mask_crop().ptr<std::uint8_t>(y);
      for (int x = 0; x < box.width; ++x) {
        if (!mask_row[x]) continue;
        const Rgb& rgb = colours[vi][k++];
        const std::int32_t s = slot[std::size_t(y) * box.width + x];
        if (s < 0) continue;
        for (int ch = 0; ch < 3; ++ch) sums[4 * std::size_t(s) + ch].fetch_add(rgb[ch], std::memory_order_relaxed);
        sums[4 * std::size_t(s) + 3].fetch_add(1, std::memory_order_relaxed);
        hit_slots.push_back(std::uint32_t(s));
        if (on_view_hits) {
          hits.push_back({std::uint32_t(y + box.y) * std::uint32_t(camera.width) + std::uint32_t(x + box.x),
                          candidate_index[std::size_t(s)]});
        }
      }
    }
    std::sort(hit_slots.begin(), hit_slots.end());
    hit_slots.erase(std::unique(hit_slots.begin(), hit_slots.end()), hit_slots.end());
    for (const std::uint32_t s : hit_slots) seen[s].fetch_add(1, std::memory_order_relaxed);
    if (on_view_hits) on_view_hits(vi, hits);
    ReportProgress(progress, "ssrm", ++done, views.size());
  });

  for (std::size_t c = 0; c < n; ++c) {
    const std::uint32_t count = sums[4 * c + 3].load();
    if (count == 0) continue;
    model.indices.push_back(candidate_index[c]);
    Rgb rgb;
    for (int ch = 0; ch < 3; ++ch) rgb[ch] = std::uint8_t((sums[4 * c + ch].load() + count / 2) / count);
    model.colours.push_back(rgb);
    model.samples.push_back(count);
    model.views.push_back(std::uint16_t(std::min<std::uint32_t>(seen[c].load(), 65535)));
  }
  return model;
}

bool FirstOccupiedVoxel(const BrickOccupancy& occupancy, const Eigen::Vector3d& origin,
                        const Eigen::Vector3d& direction, Eigen::Vector3i* voxel) {
  const VoxelGrid& g = occupancy.grid();
  const Eigen::Vector3d lo = g.origin_mm, hi = g.origin_mm + g.dims.cast<double>() * g.voxel_mm;
  const double t_enter = RayBoxEntry(origin, direction.cwiseInverse(), lo, hi);
  if (!std::isfinite(t_enter)) return false;
  const Eigen::Vector3d start = origin + t_enter * direction;
  Eigen::Vector3i v = g.VoxelOf(start);
  for (int a = 0; a < 3; ++a) v[a] = std::clamp(v[a], 0, g.dims[a] - 1);
  Eigen::Vector3i step;
  Eigen::Vector3d t_max, t_delta;
  for (int a = 0; a < 3; ++a) {
    if (direction[a] > 0) {
      step[a] = 1;
      t_max[a] = (g.origin_mm[a] + (v[a] + 1) * g.voxel_mm - origin[a]) / direction[a];
      t_delta[a] = g.voxel_mm / direction[a];
    } else if (direction[a] < 0) {
      step[a] = -1;
      t_max[a] = (g.origin_mm[a] + v[a] * g.voxel_mm - origin[a]) / direction[a];
      t_delta[a] = -g.voxel_mm / direction[a];
    } else {
      step[a] = 0;
      t_max[a] = t_delta[a] = std::numeric_limits<double>::infinity();
    }
  }
  while (g.Contains(v)) {
    if (occupancy.Occupied(v.x(), v.y(), v.z())) {
      *voxel = v;
      return true;
    }
    int a = 0;
    if (t_max[1] < t_max[a]) a = 1;
    if (t_max[2] < t_max[a]) a = 2;
    v[a] += step[a];
    t_max[a] += t_delta[a];
  }
  return false;
}

SurfaceModel ColourSurfaceByDda(const std::vector<CarvingView>& views, const std::vector<std::vector<Rgb>>& colours,
                                const Occupancy& srm) {
  CheckViews(views, colours, srm);
  const BrickOccupancy occupancy(srm);
  struct Accumulator {
    std::uint32_t sum[3] = {0, 0, 0};
    std::uint32_t count = 0;
    std::uint32_t views = 0;
    int last_view = -1;
  };
  std::map<std::uint64_t, Accumulator> accumulators;
  for (int vi = 0; vi < int(views.size()); ++vi) {
    const CarvingView& view = views[vi];
    const Eigen::Vector3d centre = CameraCentreInPlant(view);
    const cv::Rect& box = view.box();
    std::size_t k = 0;
    for (int y = 0; y < box.height; ++y)
      for (int x = 0; x < box.width; ++x) {
        if (!view.mask_crop().at<std::uint8_t>(y, x)) continue;
        const Rgb& rgb = colours[vi][k++];
        const Eigen::Vector3d d =
            view.rotation().transpose() * view.camera().Unproject({double(x + box.x), double(y + box.y)});
        Eigen::Vector3i v;
        if (!FirstOccupiedVoxel(occupancy, centre, d, &v)) continue;
        Accumulator& acc = accumulators[srm.grid.Index(v.x(), v.y(), v.z())];
        for (int ch = 0; ch < 3; ++ch) acc.sum[ch] += rgb[ch];
        ++acc.count;
        if (acc.last_view != vi) {
          acc.last_view = vi;
          ++acc.views;
        }
      }
  }
  SurfaceModel model;
  model.grid = srm.grid;
  for (const auto& [index, acc] : accumulators) {
    model.indices.push_back(index);
    Rgb rgb;
    for (int ch = 0; ch < 3; ++ch) rgb[ch] = std::uint8_t((acc.sum[ch] + acc.count / 2) / acc.count);
    model.colours.push_back(rgb);
    model.samples.push_back(acc.count);
    model.views.push_back(std::uint16_t(std::min<std::uint32_t>(acc.views, 65535)));
  }
  return model;
}

}  // namespace panicle3d::surface
