#include "panicle3d/surface/ssrm.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <memory>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "panicle3d/core/error.h"
#include "panicle3d/surface/ssrm_steps.h"

namespace panicle3d::surface {

using carving::BrickOccupancy;
using carving::CarvingView;
using carving::Occupancy;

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

// Interval arithmetic, for bounding the lens-distortion Jacobian over a region.
Interval Constant(double k) { return {k, k}; }
Interval Add(Interval a, Interval b) { return {a.lo + b.lo, a.hi + b.hi}; }
Interval Mul(Interval a, Interval b) {
  const double p[4] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  return {*std::min_element(p, p + 4), *std::max_element(p, p + 4)};
}
Interval Scale(double k, Interval a) { return k >= 0 ? Interval{k * a.lo, k * a.hi} : Interval{k * a.hi, k * a.lo}; }
Interval Square(Interval a) {
  if (a.lo >= 0) return {a.lo * a.lo, a.hi * a.hi};
  if (a.hi <= 0) return {a.hi * a.hi, a.lo * a.lo};
  return {0, std::max(a.lo * a.lo, a.hi * a.hi)};
}
double Magnitude(Interval a) { return std::max(std::abs(a.lo), std::abs(a.hi)); }

// The bounding rectangle of the table's finite entries and the largest pixel residuals
// of one row, or of the whole table once rows are merged.
struct RayStats {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -std::numeric_limits<double>::infinity();
  double y0 = std::numeric_limits<double>::infinity(), y1 = -std::numeric_limits<double>::infinity();
  double du = 0, dv = 0;
};

void FillRayTableRow(const Camera& camera, int y, RayTable* table, RayStats* s) {
  const cv::Rect& region = table->region;
  for (int x = 0; x < region.width; ++x) {
    const double u = x + region.x, v = y + region.y;
    const Eigen::Vector2d n = camera.Unproject({u, v}).head<2>();
    table->normalised[std::size_t(y) * region.width + x] = n;
    if (!(std::isfinite(n.x()) && std::isfinite(n.y()))) continue;
    s->x0 = std::min(s->x0, n.x());
    s->x1 = std::max(s->x1, n.x());
    s->y0 = std::min(s->y0, n.y());
    s->y1 = std::max(s->y1, n.y());
    const Eigen::Vector2d d = camera.Distort(n);
    s->du = std::max(s->du, std::abs(camera.fx * d.x() + camera.cx - u));
    s->dv = std::max(s->dv, std::abs(camera.fy * d.y() + camera.cy - v));
  }
}

// Per worker thread: the colour tally over all views it ran and the depth buffer of the
// view it runs.
struct Worker {
  ColourTally tally;
  SilhouetteRays silhouette;
};

// The workers' tallies summed (last_view is not needed after the views); each worker is
// released as it is added, before the model grows.
ColourTally MergeWorkers(tbb::enumerable_thread_specific<Worker>* workers, std::size_t n) {
  ColourTally total;
  total.sums.assign(4 * n, 0);
  total.seen.assign(n, 0);
  for (Worker& w : *workers) {
    for (std::size_t i = 0; i < 4 * n; ++i) total.sums[i] += w.tally.sums[i];
    for (std::size_t i = 0; i < n; ++i) total.seen[i] += w.tally.seen[i];
    w = Worker();
  }
  return total;
}

}  // namespace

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
    if (srm.grid.Contains(c))
      ThrowInputError("{}: the camera is inside the voxel grid; check the rig and the grid", views[v].name());
  }
}

SurfaceCandidates FindSurfaceCandidates(const Occupancy& srm) {
  const VoxelGrid& g = srm.grid;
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
  SurfaceCandidates candidates;
  for (std::size_t n = 0; n < srm.indices.size(); ++n) {
    if (faces[n]) {
      candidates.voxels.push_back({g.Coordinates(srm.indices[n]), faces[n]});
      candidates.indices.push_back(srm.indices[n]);
    }
  }
  return candidates;
}

JacobianBound BoundDistortionJacobian(const Camera& c, Interval x, Interval y) {
  const Interval x2 = Square(x), y2 = Square(y), xy = Mul(x, y), r2 = Add(x2, y2);
  // D_x = x L(r2) + 2 p1 x y + p2 (r2 + 2 x^2), D_y = y L(r2) + p1 (r2 + 2 y^2) + 2 p2 x y
  // with L = 1 + k1 r2 + k2 r2^2 + k3 r2^3 and L' = dL/dr2.
  const Interval radial = Add(Constant(1), Mul(r2, Add(Constant(c.k1), Mul(r2, Add(Constant(c.k2), Scale(c.k3, r2))))));
  const Interval slope = Add(Constant(c.k1), Mul(r2, Add(Constant(2 * c.k2), Scale(3 * c.k3, r2))));
  JacobianBound b;
  b.xx = Magnitude(Add(Add(radial, Scale(2, Mul(x2, slope))), Add(Scale(2 * c.p1, y), Scale(6 * c.p2, x))));
  b.xy = Magnitude(Add(Scale(2, Mul(xy, slope)), Add(Scale(2 * c.p1, x), Scale(2 * c.p2, y))));
  b.yy = Magnitude(Add(Add(radial, Scale(2, Mul(y2, slope))), Add(Scale(6 * c.p1, y), Scale(2 * c.p2, x))));
  // Headroom for the rounding of the bound itself.
  b.xx *= 1 + 1e-9;
  b.xy *= 1 + 1e-9;
  b.yy *= 1 + 1e-9;
  return b;
}

RayTable MakeRayTable(const Camera& camera, const cv::Rect& region) {
  RayTable table;
  table.region = region;
  table.normalised.resize(std::size_t(region.area()));
  std::vector<RayStats> rows(std::size_t(region.height));
  tbb::parallel_for(0, region.height, [&](int y) { FillRayTableRow(camera, y, &table, &rows[std::size_t(y)]); });
  table.x0 = table.y0 = std::numeric_limits<double>::infinity();
  table.x1 = table.y1 = -std::numeric_limits<double>::infinity();
  for (const RayStats& s : rows) {
    table.x0 = std::min(table.x0, s.x0);
    table.x1 = std::max(table.x1, s.x1);
    table.y0 = std::min(table.y0, s.y0);
    table.y1 = std::max(table.y1, s.y1);
    table.residual_u = std::max(table.residual_u, s.du);
    table.residual_v = std::max(table.residual_v, s.dv);
  }
  if (table.x0 <= table.x1 && table.y0 <= table.y1) {
    table.jacobian = BoundDistortionJacobian(camera, {table.x0, table.x1}, {table.y0, table.y1});
  }
  return table;
}

cv::Rect UnionOfBoxes(const std::vector<CarvingView>& views) {
  cv::Rect region;
  for (const CarvingView& view : views) region |= view.box();
  return region;
}

ViewGeometry MakeViewGeometry(const CarvingView& view, double voxel_mm) {
  ViewGeometry g;
  g.box = view.box();
  g.box_u1 = g.box.x + g.box.width - 1;
  g.box_v1 = g.box.y + g.box.height - 1;
  g.centre = CameraCentreInPlant(view);
  g.plant_from_camera = view.rotation().transpose();
  const double h = 0.5 * voxel_mm;
  for (int k = 0; k < 8; ++k) {
    g.corner_offset[k] = view.rotation() * Eigen::Vector3d((k & 1) ? h : -h, (k & 2) ? h : -h, (k & 4) ? h : -h);
  }
  return g;
}

// With all corners in front of the camera, the rays that meet the (convex) voxel are
// those whose normalised coordinates lie in the convex hull of the projected corners, so
// in their bounding rectangle N. Only pixels' rays n(p) matter and they all lie in the
// table's rectangle, so N can be clipped to it; and since p = f D(n(p)) + c up to the
// table's residual, the Jacobian bound puts p within f (J |n(p) - m|) + residual of the
// projection of N's centre m.
bool VoxelFootprint(const ViewGeometry& view, const RayTable& rays, const Camera& camera, const Eigen::Vector3d& q,
                    Footprint* f) {
  // Slack for rounding: the projected corners and the slab test carry relative errors of
  // ~1e-16, the pixel bounds ~1e-12 px; these margins exceed them by orders of magnitude.
  constexpr double kNormalisedMargin = 1e-9;
  constexpr double kPixelMargin = 1e-6;
  const cv::Rect& box = view.box;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d p = q + view.corner_offset[k];
    if (!(p.z() > 0)) {
      // Straddles the camera plane (only possible next to the camera): every pixel of
      // the box may see it.
      *f = {box.x, view.box_u1, box.y, view.box_v1};
      return true;
    }
    const double w = 1 / p.z(), x = p.x() * w, y = p.y() * w;
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  x0 = std::max(x0 - kNormalisedMargin, rays.x0);
  x1 = std::min(x1 + kNormalisedMargin, rays.x1);
  y0 = std::max(y0 - kNormalisedMargin, rays.y0);
  y1 = std::min(y1 + kNormalisedMargin, rays.y1);
  if (!(x0 <= x1 && y0 <= y1)) return false;
  const double hx = 0.5 * (x1 - x0), hy = 0.5 * (y1 - y0);
  const Eigen::Vector2d dm = camera.Distort({0.5 * (x0 + x1), 0.5 * (y0 + y1)});  // D(m)
  const double uc = camera.fx * dm.x() + camera.cx, vc = camera.fy * dm.y() + camera.cy;
  const double ru = camera.fx * (rays.jacobian.xx * hx + rays.jacobian.xy * hy) + rays.residual_u + kPixelMargin;
  const double rv = camera.fy * (rays.jacobian.xy * hx + rays.jacobian.yy * hy) + rays.residual_v + kPixelMargin;
  const double u0 = std::ceil(uc - ru), u1 = std::floor(uc + ru);
  const double v0 = std::ceil(vc - rv), v1 = std::floor(vc + rv);
  if (!(u0 <= view.box_u1 && u1 >= box.x && v0 <= view.box_v1 && v1 >= box.y)) return false;
  *f = {int(std::max(u0, double(box.x))), int(std::min(u1, double(view.box_u1))), int(std::max(v0, double(box.y))),
        int(std::min(v1, double(view.box_v1)))};
  return true;
}

std::uint32_t LoadSilhouetteRays(const CarvingView& view, const ViewGeometry& geometry, const RayTable& rays,
                                 SilhouetteRays* out) {
  const cv::Rect& box = view.box();
  const cv::Rect& region = rays.region;
  const int words = (box.width + 63) / 64;
  out->words = words;
  out->bits.assign(std::size_t(words) * box.height, 0);
  out->rank.resize(out->bits.size());
  std::vector<PixelRay>& depth = out->depth;
  depth.clear();
  std::uint32_t pixels = 0;
  for (int y = 0; y < box.height; ++y) {
    const std::uint8_t* mask_row = view.mask_crop().ptr<std::uint8_t>(y);
    std::uint64_t* bit_row = out->bits.data() + std::size_t(y) * words;
    const Eigen::Vector2d* ray_row =
        rays.normalised.data() + std::size_t(y + box.y - region.y) * region.width + (box.x - region.x);
    for (int x = 0; x < box.width; ++x) {
      if (!mask_row[x]) continue;
      bit_row[x >> 6] |= std::uint64_t(1) << (x & 63);
      const Eigen::Vector2d& xy = ray_row[x];
      depth.push_back({(geometry.plant_from_camera * Eigen::Vector3d(xy.x(), xy.y(), 1.0)).cwiseInverse(),
                       std::numeric_limits<double>::infinity(), -1});
    }
    std::uint32_t* rank_row = out->rank.data() + std::size_t(y) * words;
    for (int w = 0; w < words; ++w) {
      rank_row[w] = pixels;
      pixels += std::uint32_t(__builtin_popcountll(bit_row[w]));
    }
  }
  return pixels;
}

void SplatCandidates(const CarvingView& view, const ViewGeometry& geometry, const RayTable& rays, const VoxelGrid& g,
                     const std::vector<SurfaceCandidate>& candidates, SilhouetteRays* silhouette) {
  const cv::Rect& box = geometry.box;
  const int words = silhouette->words;
  std::vector<PixelRay>& depth = silhouette->depth;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const SurfaceCandidate& cand = candidates[c];
    const Eigen::Vector3d lo = g.origin_mm + cand.voxel.cast<double>() * g.voxel_mm;
    const Eigen::Vector3d hi = lo.array() + g.voxel_mm;
    if (!FacesCamera(cand.empty_faces, lo, hi, geometry.centre)) continue;
    Footprint f;
    if (!VoxelFootprint(geometry, rays, view.camera(), view.ToCamera(0.5 * (lo + hi)), &f)) continue;
    for (int v = f.v0; v <= f.v1; ++v) {
      const std::uint64_t* bit_row = silhouette->bits.data() + std::size_t(v - box.y) * words;
      const std::uint32_t* rank_row = silhouette->rank.data() + std::size_t(v - box.y) * words;
      for (int x = f.u0 - box.x; x <= f.u1 - box.x; ++x) {
        const std::uint64_t word = bit_row[x >> 6];
        if (!((word >> (x & 63)) & 1)) continue;
        const std::uint32_t k =
            rank_row[x >> 6] + std::uint32_t(__builtin_popcountll(word & ((std::uint64_t(1) << (x & 63)) - 1)));
        PixelRay& ray = depth[k];
        const double t = RayBoxEntry(geometry.centre, ray.inverse_direction, lo, hi);
        if (t < ray.t) {  // strict: on a tie the earlier (smaller index) voxel stays
          ray.t = t;
          ray.slot = std::int32_t(c);
        }
      }
    }
  }
}

void TallyFirstHits(const std::vector<PixelRay>& depth, const std::vector<Rgb>& colours, int view, ColourTally* tally) {
  for (std::size_t k = 0; k < depth.size(); ++k) {
    const std::int32_t s = depth[k].slot;
    if (s < 0) continue;
    const Rgb& rgb = colours[k];
    std::uint32_t* sum = tally->sums.data() + 4 * std::size_t(s);
    for (int ch = 0; ch < 3; ++ch) sum[ch] += rgb[ch];
    ++sum[3];
    if (tally->last_view[std::size_t(s)] != view) {
      tally->last_view[std::size_t(s)] = view;
      ++tally->seen[std::size_t(s)];
    }
  }
}

std::vector<FirstHit> FirstHitsOfView(const SilhouetteRays& silhouette, const cv::Rect& box, int image_width,
                                      const std::vector<std::uint64_t>& candidate_indices) {
  std::vector<FirstHit> hits;
  const int words = silhouette.words;
  for (int y = 0; y < box.height; ++y) {
    for (int w = 0; w < words; ++w) {
      std::uint32_t k = silhouette.rank[std::size_t(y) * words + w];
      for (std::uint64_t word = silhouette.bits[std::size_t(y) * words + w]; word != 0; word &= word - 1, ++k) {
        const std::int32_t s = silhouette.depth[k].slot;
        if (s < 0) continue;
        const int x = 64 * w + __builtin_ctzll(word);
        hits.push_back({std::uint32_t(y + box.y) * std::uint32_t(image_width) + std::uint32_t(x + box.x),
                        candidate_indices[std::size_t(s)]});
      }
    }
  }
  return hits;
}

void AppendMeanColours(const ColourTally& total, const std::vector<std::uint64_t>& candidate_indices,
                       SurfaceModel* model) {
  for (std::size_t c = 0; c < candidate_indices.size(); ++c) {
    const std::uint32_t count = total.sums[4 * c + 3];
    if (count == 0) continue;
    model->indices.push_back(candidate_indices[c]);
    Rgb rgb;
    for (int ch = 0; ch < 3; ++ch) rgb[ch] = std::uint8_t((total.sums[4 * c + ch] + count / 2) / count);
    model->colours.push_back(rgb);
    model->samples.push_back(count);
    model->views.push_back(std::uint16_t(std::min<std::uint32_t>(total.seen[c], 65535)));
  }
}

SurfaceModel ColourSurface(const std::vector<CarvingView>& views, const std::vector<std::vector<Rgb>>& colours,
                           const Occupancy& srm, const FirstHitCallback& on_view_hits,
                           const ProgressCallback& progress) {
  CheckViews(views, colours, srm);
  SurfaceModel model;
  model.grid = srm.grid;
  model.unexplained_pixels.resize(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) model.unexplained_pixels[v] = views[v].foreground_pixels();
  if (views.empty() || srm.indices.empty()) return model;
  const SurfaceCandidates candidates = FindSurfaceCandidates(srm);
  const std::size_t n = candidates.voxels.size();
  const RayTable rays = MakeRayTable(views[0].camera(), UnionOfBoxes(views));
  tbb::enumerable_thread_specific<Worker> workers([n] { return Worker{ColourTally(n), {}}; });
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(0, int(views.size()), 1, [&](int vi) {
    const CarvingView& view = views[vi];
    const ViewGeometry geometry = MakeViewGeometry(view, srm.grid.voxel_mm);
    Worker& worker = workers.local();
    const std::uint32_t pixels = LoadSilhouetteRays(view, geometry, rays, &worker.silhouette);
    if (pixels != colours[vi].size()) ThrowInternalError("ColourSurface: the silhouette of {} changed", view.name());
    SplatCandidates(view, geometry, rays, srm.grid, candidates.voxels, &worker.silhouette);
    TallyFirstHits(worker.silhouette.depth, colours[vi], vi, &worker.tally);
    model.unexplained_pixels[std::size_t(vi)] =
        std::size_t(std::count_if(worker.silhouette.depth.begin(), worker.silhouette.depth.end(),
                                  [](const PixelRay& ray) { return ray.slot < 0; }));
    // Last: the callback may run TBB work, during which this thread can start another
    // view with the same Worker.
    if (on_view_hits) {
      on_view_hits(vi, FirstHitsOfView(worker.silhouette, view.box(), view.camera().width, candidates.indices));
    }
    ReportProgress(progress, "ssrm", ++done, views.size());
  });
  AppendMeanColours(MergeWorkers(&workers, n), candidates.indices, &model);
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
  std::vector<std::uint64_t> unexplained(views.size(), 0);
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
        if (!FirstOccupiedVoxel(occupancy, centre, d, &v)) {
          ++unexplained[std::size_t(vi)];
          continue;
        }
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
  model.unexplained_pixels = unexplained;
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
