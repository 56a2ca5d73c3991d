#pragma once
// Internal to carving/: one cell of voxels against one view, decided as the hierarchical
// carvers (sfs.cc, sole_carving.cc) decide it, so that both agree on every cell: the
// padded pixel rectangle of the cell's voxel-centre box, settled whole by the view's
// integral image when it is all background or all silhouette.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/sfs.h"
#include "panicle3d/carving/voxel_test.h"

namespace panicle3d::carving {

enum class Verdict { kCarved, kPass, kStraddle };

struct Cell {
  Eigen::Vector3i lo, hi;  // voxel range [lo, hi)
};

// The children of `cell` (every axis longer than one voxel split in two) into children[],
// in a fixed order; returns how many (2 to 8).
inline int SplitCell(const Cell& cell, Cell children[8]) {
  const Eigen::Vector3i size = cell.hi - cell.lo;
  const Eigen::Vector3i mid = cell.lo + (size.array() / 2).max(1).matrix();
  int count = 0;
  for (int c = 0; c < 8; ++c) {
    Cell child;
    bool empty = false;
    for (int a = 0; a < 3; ++a) {
      const bool upper = (c >> a) & 1;
      if (upper && size[a] == 1) empty = true;
      child.lo[a] = upper ? mid[a] : cell.lo[a];
      child.hi[a] = upper ? cell.hi[a] : (size[a] == 1 ? cell.hi[a] : mid[a]);
    }
    if (!empty) children[count++] = child;
  }
  return count;
}

// A leaf's live voxels as coordinate arrays, readable up to a multiple of 16 past the end.
struct LeafVoxels {
  std::vector<std::int32_t> i, j, k;
  void Resize(std::size_t count) {
    const std::size_t padded = (count + 15) / 16 * 16;
    if (i.size() < padded) {
      i.resize(padded);
      j.resize(padded);
      k.resize(padded);
    }
  }
};

// A cell's padded pixel rectangle in one view, or the verdict when the projection alone
// decides (behind the camera, outside the image).
struct Footprint {
  bool decided = false;
  Verdict verdict = Verdict::kStraddle;
  bool fully_inside = false;
  PixelRect clipped;
};

class CellClassifier {
 public:
  explicit CellClassifier(const SfsOptions& options) : options_(options) {}

  Footprint Project(const CarvingView& view, const Cell& cell) const {
    Footprint f;
    f.decided = true;
    const Verdict unseen = options_.outside_image_carves ? Verdict::kCarved : Verdict::kPass;
    const VoxelGrid& g = options_.grid;
    const Eigen::Vector3d lo = g.Centre(cell.lo.x(), cell.lo.y(), cell.lo.z());
    const Eigen::Vector3d hi = g.Centre(cell.hi.x() - 1, cell.hi.y() - 1, cell.hi.z() - 1);
    double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
    int behind = 0;
    // Corners as one transformed corner plus the transformed edges: a few ulps away from
    // transforming each corner, far inside the padding below.
    const Eigen::Vector3d q0 = view.ToCamera(lo);
    const Eigen::Matrix3d& r = view.rotation();
    const Eigen::Vector3d ex = r.col(0) * (hi.x() - lo.x()), ey = r.col(1) * (hi.y() - lo.y()),
                          ez = r.col(2) * (hi.z() - lo.z());
    // Eight corners in one AVX2 pass where available, instead of eight double-precision
    // projections; its box is widened by its rounding bound, so it holds the
    // double-precision box the loop below computes otherwise.
    const bool single = options_.voxel_test != VoxelTestKernel::kScalar &&
                        ProjectedCornerBounds(view.camera(), q0, ex, ey, ez, &x0, &y0, &x1, &y1);
    for (int c = 0; c < 8 && !single; ++c) {
      Eigen::Vector3d q = q0;
      if (c & 1) q += ex;
      if (c & 2) q += ey;
      if (c & 4) q += ez;
      if (!(q.z() > 1e-6)) {
        ++behind;
        continue;
      }
      const Eigen::Vector2d px = view.camera().Project(q);
      x0 = std::min(x0, px.x());
      x1 = std::max(x1, px.x());
      y0 = std::min(y0, px.y());
      y1 = std::max(y1, px.y());
    }
    if (behind == 8) {
      f.verdict = unseen;
      return f;
    }
    if (behind > 0 || !std::isfinite(x0 + x1 + y0 + y1)) {
      f.verdict = Verdict::kStraddle;
      return f;
    }
    const double pad = options_.pad_px + options_.pad_fraction * std::max(x1 - x0, y1 - y0);
    const Camera& cam = view.camera();
    // Far outside the image: everything is outside (guards the int conversions).
    if (x1 + pad < -1.0 || y1 + pad < -1.0 || x0 - pad > cam.width + 1.0 || y0 - pad > cam.height + 1.0) {
      f.verdict = unseen;
      return f;
    }
    const double limit = 4.0 * (cam.width + cam.height) + 16.0;
    PixelRect rect;
    rect.u0 = int(std::floor(std::max(x0 - pad, -limit) + 0.5));
    rect.u1 = int(std::floor(std::min(x1 + pad, limit) + 0.5));
    rect.v0 = int(std::floor(std::max(y0 - pad, -limit) + 0.5));
    rect.v1 = int(std::floor(std::min(y1 + pad, limit) + 0.5));
    f.fully_inside = rect.u0 >= 0 && rect.v0 >= 0 && rect.u1 < cam.width && rect.v1 < cam.height;
    f.clipped = PixelRect{std::max(rect.u0, 0), std::max(rect.v0, 0), std::min(rect.u1, cam.width - 1),
                          std::min(rect.v1, cam.height - 1)};
    if (f.clipped.Empty()) {
      f.verdict = unseen;
      return f;
    }
    f.decided = false;
    return f;
  }

  // *fill receives the silhouette fraction of the cell's (block-enclosed) rectangle when
  // the verdict is kStraddle: views where little of the cell is silhouette carve most.
  Verdict Decide(const CarvingView& view, const Footprint& f, float* fill) const {
    *fill = 1.0f;
    if (f.decided) return f.verdict;
    std::uint64_t area = 0;
    const std::uint64_t count = view.CountInBlocks(f.clipped, &area);
    if (count == 0 && (f.fully_inside || options_.outside_image_carves)) return Verdict::kCarved;
    if (count == area && (f.fully_inside || !options_.outside_image_carves)) {
      // The enclosing block rectangle is all silhouette; it contains `clipped`.
      return Verdict::kPass;
    }
    *fill = float(double(count) / double(area));
    return Verdict::kStraddle;
  }

  Verdict Classify(const CarvingView& view, const Cell& cell, float* fill) const {
    return Decide(view, Project(view, cell), fill);
  }

 private:
  const SfsOptions& options_;
};

inline std::vector<GridInView> GridInViews(const std::vector<CarvingView>& views, const VoxelGrid& grid) {
  std::vector<GridInView> out;
  out.reserve(views.size());
  for (const CarvingView& view : views) out.emplace_back(view, grid);
  return out;
}

}  // namespace panicle3d::carving
