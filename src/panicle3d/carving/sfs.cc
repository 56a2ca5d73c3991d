#include "panicle3d/carving/sfs.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <tbb/parallel_for.h>

#include "panicle3d/carving/cell_classifier.h"
#include "panicle3d/carving/voxel_test.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"

namespace panicle3d::carving {

void SfsOptions::Declare(OptionSet& set) {
  grid.Declare(set);
  set.Flag("outside_image_carves", &outside_image_carves,
           "a voxel outside a view's image is carved (default: only views that see it carve)");
  // The cell sizes and the voxel test change how fast, never which voxels survive.
  set.Int("sfs_top_cell", &top_cell_voxels, "side of the top-level carving cells, voxels")
      .Range(1, 1024)
      .NoEffectOnOutput();
  set.Int("sfs_leaf_cell", &leaf_cell_voxels, "cells at most this many voxels a side test voxel by voxel")
      .Range(1, 1024)
      .NoEffectOnOutput();
  set.Number("sfs_pad_px", &pad_px, "padding of a projected cell rectangle, px on each side").Min(0).Max(1e6);
  set.Number("sfs_pad_fraction", &pad_fraction, "padding of a projected cell rectangle, share of its larger side")
      .Range(0, 10);
  set.Enum(
         "voxel_test", &voxel_test,
         {{VoxelTestKernel::kScalar, "scalar"}, {VoxelTestKernel::kAvx2, "avx2"}, {VoxelTestKernel::kAvx512, "avx512"}},
         "voxel test of the carving leaves (same voxels with each; default: the widest this CPU has)")
      .NoEffectOnOutput();
}

void SfsOptions::Check() const {
  CheckDeclaredRanges(*this);
  grid.CheckDeclared();
  if (leaf_cell_voxels > top_cell_voxels) {
    ThrowOptionError("sfs_leaf_cell", "{} is larger than `sfs_top_cell` {}; give at most the top cell",
                     leaf_cell_voxels, top_cell_voxels);
  }
  if (!VoxelTestKernelAvailable(voxel_test)) {
    ThrowOptionError("voxel_test", "{}: this CPU does not have it; give scalar{} (same voxels with each)",
                     VoxelTestKernelName(voxel_test),
                     VoxelTestKernelAvailable(VoxelTestKernel::kAvx2) ? " or avx2" : "");
  }
}

std::vector<int> CarvingOrder(const std::vector<CarvingView>& views) {
  const int n = int(views.size());
  std::vector<Eigen::Vector3d> directions(n);
  for (int i = 0; i < n; ++i) {
    // Optical axis in the plant frame.
    directions[i] = views[i].rotation().transpose() * Eigen::Vector3d::UnitZ();
  }
  std::vector<int> order;
  std::vector<double> best_cos(n, -2.0);  // max cosine to any chosen view
  std::vector<bool> used(n, false);
  for (int step = 0; step < n; ++step) {
    int pick = -1;
    for (int i = 0; i < n; ++i) {
      if (!used[i] && (pick < 0 || best_cos[i] < best_cos[pick])) pick = i;
    }
    used[pick] = true;
    order.push_back(pick);
    for (int i = 0; i < n; ++i) best_cos[i] = std::max(best_cos[i], directions[i].dot(directions[pick]));
  }
  return order;
}

namespace {

// A leaf tests itself as a whole against a view only while more voxels than this live in it
// (see CarveLeaf).
constexpr std::size_t kCellTestAboveVoxels = 128;

class HierarchicalCarver {
 public:
  HierarchicalCarver(const std::vector<CarvingView>& views, const SfsOptions& options)
      : views_(views), options_(options), cells_(options), grid_in_views_(GridInViews(views, options.grid)) {}

  // A leaf cell, view by view (in its parent's order) over its live voxels: consecutive
  // tests of one view land in a few pixels of one mask. The cell as a whole is tested
  // against a view only while many voxels live: a cell test costs about nine voxel tests
  // and rarely decides anything once the voxels left lie on the surface, so skipping it
  // then saves more than the voxel tests it adds (the exact threshold matters little:
  // docs/benchmarks.md#carver-design-choices). The live voxels are kept as coordinate
  // arrays for KeepSurvivors' SIMD tests.
  void CarveLeaf(const Cell& cell, const std::vector<int>& active, std::vector<std::uint64_t>* out) const {
    const VoxelGrid& g = options_.grid;
    thread_local LeafVoxels alive;  // leaves do not recurse: one per thread suffices
    const Eigen::Vector3i size = cell.hi - cell.lo;
    alive.Resize(std::size_t(size.x()) * std::size_t(size.y()) * std::size_t(size.z()));
    // Bounds in locals and restrict pointers: the stores cannot alias them, so each row is
    // a few vector stores instead of a scalar loop, which every leaf runs.
    // (The pointers live in their own block: the arrays are read through others below.)
    int n = 0;
    {
      const int i0 = cell.lo.x(), row = size.x(), j0 = cell.lo.y(), j1 = cell.hi.y(), k0 = cell.lo.z(),
                k1 = cell.hi.z();
      std::int32_t* __restrict ii = alive.i.data();
      std::int32_t* __restrict jj = alive.j.data();
      std::int32_t* __restrict kk = alive.k.data();
      for (int k = k0; k < k1; ++k)
        for (int j = j0; j < j1; ++j, n += row)
          for (int d = 0; d < row; ++d) {
            ii[n + d] = i0 + d;
            jj[n + d] = j;
            kk[n + d] = k;
          }
    }
    // Every live voxel is within size - 1 of the first on each axis.
    const int span = size.maxCoeff() - 1;
    for (std::size_t a = 0; a < active.size(); ++a) {
      const int v = active[a];
      const CarvingView& view = views_[v];
      const bool near_first = span <= grid_in_views_[v].filter.max_offset;
      if (std::size_t(n) > kCellTestAboveVoxels) {
        float fill = 1.0f;
        const Verdict verdict = cells_.Classify(view, cell, &fill);
        if (verdict == Verdict::kCarved) return;
        if (verdict == Verdict::kPass) continue;
      }
      // The next view's tiles load while this view is tested, so their cache misses overlap
      // the tests instead of stalling them.
      if (a + 1 < active.size()) PrefetchLeafTiles(active[a + 1], cell);
      n = KeepSurvivors(view, grid_in_views_[v], options_.outside_image_carves, options_.voxel_test, alive.i.data(),
                        alive.j.data(), alive.k.data(), n, nullptr, near_first);
      if (n == 0) return;
    }
    for (int a = 0; a < n; ++a) out->push_back(g.Index(alive.i[a], alive.j[a], alive.k[a]));
  }

  // Asks the cache for the bit tiles around the projection of a leaf's centre in view v.
  void PrefetchLeafTiles(int v, const Cell& cell) const {
    const CarvingView& view = views_[v];
    const GridInView& g = grid_in_views_[v];
    const Eigen::Vector3d q = g.first + g.step_i * (0.5 * (cell.lo.x() + cell.hi.x() - 1)) +
                              g.step_j * (0.5 * (cell.lo.y() + cell.hi.y() - 1)) +
                              g.step_k * (0.5 * (cell.lo.z() + cell.hi.z() - 1));
    if (!(q.z() > 0)) return;
    const Camera& cam = view.camera();
    const cv::Rect& box = view.box();
    const Eigen::Vector2d pixel = cam.Project(q);
    const double u = pixel.x() - box.x, w = pixel.y() - box.y;
    if (!(u > -1e6 && u < 1e6 && w > -1e6 && w < 1e6)) return;
    // Tiles each side of the centre's: a leaf's footprint spans a few tiles (a smaller or
    // larger radius was no faster, docs/benchmarks.md#carver-design-choices).
    const int r = 2;
    const int tx = int(std::floor(u)) >> 3, ty = int(std::floor(w)) >> 3;
    const int rows = (box.height + 7) / 8, cols = view.tiles_per_row();
    const int x0 = std::max(tx - r, 0), x1 = std::min(tx + r, cols - 1);
    if (x1 < x0) return;
    for (int y = std::max(ty - r, 0); y <= std::min(ty + r, rows - 1); ++y) {
      const std::uint64_t* row = view.tiles() + std::size_t(y) * std::size_t(cols);
      __builtin_prefetch(row + x0);
      __builtin_prefetch(row + x1);
    }
  }

  struct Scratch {                               // per recursion depth, reused across cells
    std::vector<std::pair<float, int>> by_fill;  // (fill, position in the parent's view list)
    std::vector<int> views;
  };

  // Appends surviving voxel indices of `cell` given the views still undecided.
  void Carve(const Cell& cell, const std::vector<int>& active, int depth, std::vector<Scratch>* scratch,
             std::vector<std::uint64_t>* out) const {
    if ((cell.hi - cell.lo).maxCoeff() <= options_.leaf_cell_voxels) return CarveLeaf(cell, active, out);
    if (int(scratch->size()) <= depth) scratch->resize(depth + 1);
    Scratch& level = (*scratch)[depth];
    level.by_fill.clear();
    // Views in batches: all footprints of a batch first, prefetching their integral-image
    // entries, then the counts, so that the cache misses of a batch overlap.
    constexpr std::size_t kBatch = 8;
    Footprint footprints[kBatch];
    for (std::size_t b = 0; b < active.size(); b += kBatch) {
      const std::size_t e = std::min(active.size(), b + kBatch);
      for (std::size_t a = b; a < e; ++a) {
        footprints[a - b] = cells_.Project(views_[active[a]], cell);
        if (!footprints[a - b].decided) views_[active[a]].PrefetchBlocks(footprints[a - b].clipped);
      }
      for (std::size_t a = b; a < e; ++a) {
        float fill = 1.0f;
        const Verdict verdict = cells_.Decide(views_[active[a]], footprints[a - b], &fill);
        if (verdict == Verdict::kCarved) return;
        if (verdict == Verdict::kStraddle) level.by_fill.emplace_back(fill, int(a));
      }
    }
    // Emptiest views first, here and in the children: a voxel or child cell is then
    // usually carved by the first view that looks at it, which spares the other views'
    // tests. The set carved does not depend on the order; ties keep the parent's order, so
    // the work is deterministic.
    // (std::sort on (fill, position) is that order without stable_sort's buffer allocation.)
    std::sort(level.by_fill.begin(), level.by_fill.end());
    std::vector<int>& remaining = level.views;
    remaining.clear();
    for (const auto& fv : level.by_fill) remaining.push_back(active[std::size_t(fv.second)]);
    const VoxelGrid& g = options_.grid;
    if (remaining.empty()) {
      for (int k = cell.lo.z(); k < cell.hi.z(); ++k)
        for (int j = cell.lo.y(); j < cell.hi.y(); ++j)
          for (int i = cell.lo.x(); i < cell.hi.x(); ++i) out->push_back(g.Index(i, j, k));
      return;
    }
    // Split every axis longer than one voxel in two; the copy keeps `remaining` valid
    // while deeper levels reuse the scratch buffers.
    const std::vector<int> undecided = remaining;
    Cell children[8];
    const int count = SplitCell(cell, children);
    for (int c = 0; c < count; ++c) Carve(children[c], undecided, depth + 1, scratch, out);
  }

 private:
  const std::vector<CarvingView>& views_;
  const SfsOptions& options_;
  const CellClassifier cells_;
  const std::vector<GridInView> grid_in_views_;
};

void CheckViews(const std::vector<CarvingView>& views) {
  if (views.empty()) ThrowInputError("no views to carve with; give at least one image");
}

// Joins the top cells' survivors (cell c = cx + cells.x * (cy + cells.y * cz), any order
// inside a cell) into one ascending list, freeing them as it goes. No global sort: each
// cell is sorted on its own (a few thousand indices, in cache), and inside one slab of
// cells (one cz) grid row (k, j) is the concatenation of that row's runs in the cells
// cx = 0, 1, ... of cy = j / s, so a cursor per cell, walked row by row, merges them.
// The work is the survivors plus s * s row checks per non-empty cell.
std::vector<std::uint64_t> JoinAscending(std::vector<std::vector<std::uint64_t>>* per_cell,
                                         const Eigen::Vector3i& cells, int s, const VoxelGrid& g) {
  const std::size_t cells_per_slab = std::size_t(cells.x()) * std::size_t(cells.y());
  std::vector<std::size_t> slab_begin(std::size_t(cells.z()) + 1, 0);
  const auto slab_cells = [&](int cz) { return per_cell->data() + std::size_t(cz) * cells_per_slab; };
  for (int cz = 0; cz < cells.z(); ++cz) {
    std::size_t n = 0;
    for (std::size_t c = 0; c < cells_per_slab; ++c) n += slab_cells(cz)[c].size();
    slab_begin[std::size_t(cz) + 1] = slab_begin[std::size_t(cz)] + n;
  }
  std::vector<std::uint64_t> out(slab_begin.back());
  tbb::parallel_for(0, cells.z(), [&](int cz) {
    std::vector<std::uint64_t>* slab = slab_cells(cz);
    struct Cursor {
      const std::uint64_t* next;
      const std::uint64_t* end;
    };
    std::vector<Cursor> cursors;                                     // non-empty cells by (cy, cx)
    std::vector<std::size_t> row_begin(std::size_t(cells.y()) + 1);  // cursors of cell row cy
    for (int cy = 0; cy < cells.y(); ++cy) {
      row_begin[std::size_t(cy)] = cursors.size();
      for (int cx = 0; cx < cells.x(); ++cx) {
        std::vector<std::uint64_t>& v = slab[std::size_t(cy) * std::size_t(cells.x()) + std::size_t(cx)];
        if (v.empty()) continue;
        std::sort(v.begin(), v.end());
        cursors.push_back({v.data(), v.data() + v.size()});
      }
    }
    row_begin[std::size_t(cells.y())] = cursors.size();
    std::uint64_t* dst = out.data() + slab_begin[std::size_t(cz)];
    const int k_end = std::min((cz + 1) * s, g.dims.z());
    for (int k = cz * s; k < k_end; ++k)
      for (int cy = 0; cy < cells.y(); ++cy) {
        const std::size_t first = row_begin[std::size_t(cy)], last = row_begin[std::size_t(cy) + 1];
        if (first == last) continue;
        const int j_end = std::min((cy + 1) * s, g.dims.y());
        for (int j = cy * s; j < j_end; ++j) {
          const std::uint64_t next_row = g.Index(0, j, k) + std::uint64_t(g.dims.x());
          for (std::size_t c = first; c < last; ++c)
            while (cursors[c].next != cursors[c].end && *cursors[c].next < next_row) *dst++ = *cursors[c].next++;
        }
      }
    for (std::size_t c = 0; c < cells_per_slab; ++c) std::vector<std::uint64_t>().swap(slab[c]);
  });
  return out;
}

}  // namespace

Occupancy CarveHierarchical(const std::vector<CarvingView>& views, const SfsOptions& options,
                            const ProgressCallback& progress) {
  options.Check();
  CheckViews(views);
  const VoxelGrid& g = options.grid;
  const int s = options.top_cell_voxels;
  const Eigen::Vector3i cells = (g.dims.array() + s - 1) / s;
  const std::size_t cell_count = std::size_t(cells.x()) * cells.y() * cells.z();
  const std::vector<int> order = CarvingOrder(views);
  const HierarchicalCarver carver(views, options);

  std::vector<std::vector<std::uint64_t>> per_cell(cell_count);
  std::atomic<std::uint64_t> survivors{0};
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cell_count, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<HierarchicalCarver::Scratch> scratch;
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      const Eigen::Vector3i ci(int(c % cells.x()), int((c / cells.x()) % cells.y()),
                               int(c / (std::size_t(cells.x()) * cells.y())));
      Cell cell;
      cell.lo = ci * s;
      cell.hi = (cell.lo.array() + s).min(g.dims.array()).matrix();
      carver.Carve(cell, order, 0, &scratch, &per_cell[c]);
      const std::uint64_t total = survivors += per_cell[c].size();
      if (options.max_voxels && total > options.max_voxels) {
        ThrowInputError("`grid_dims`/`voxel_mm`: more than {} voxels survive carving, more than memory allows; use a "
                        "coarser `voxel_mm`, a smaller grid or tighter silhouettes",
                        options.max_voxels);
      }
      ReportProgress(progress, "sfs", ++done, cell_count);
    }
  });
  Occupancy result;
  result.grid = g;
  result.indices = JoinAscending(&per_cell, cells, s, g);
  return result;
}

Occupancy CarveDense(const std::vector<CarvingView>& views, const SfsOptions& options, int k_begin, int k_end) {
  options.Check();
  CheckViews(views);
  const VoxelGrid& g = options.grid;
  if (k_end < 0 || k_end > g.dims.z()) k_end = g.dims.z();
  k_begin = std::clamp(k_begin, 0, k_end);
  std::vector<std::vector<std::uint64_t>> per_slice(std::size_t(k_end - k_begin));
  const std::vector<GridInView> grid_in_views = GridInViews(views, g);
  tbb::parallel_for(k_begin, k_end, [&](int k) {
    auto& out = per_slice[std::size_t(k - k_begin)];
    for (int j = 0; j < g.dims.y(); ++j)
      for (int i = 0; i < g.dims.x(); ++i) {
        bool survives = true;
        for (std::size_t v = 0; v < views.size() && survives; ++v) {
          const GridInView& in_view = grid_in_views[v];
          survives = Survives(views[v], in_view.At(in_view.RowStart(j, k), i), options.outside_image_carves);
        }
        if (survives) out.push_back(g.Index(i, j, k));
      }
  });
  Occupancy result;
  result.grid = g;
  for (const auto& v : per_slice) result.indices.insert(result.indices.end(), v.begin(), v.end());
  return result;  // slices in order, i fastest: already ascending
}

}  // namespace panicle3d::carving
