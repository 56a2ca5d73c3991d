#include "panicle3d/carving/sole_carving.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <utility>
#include <vector>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "panicle3d/carving/cell_classifier.h"
#include "panicle3d/carving/voxel_test.h"
#include "panicle3d/core/error.h"

namespace panicle3d::carving {
namespace {

std::uint64_t Volume(const Cell& cell) {
  const Eigen::Vector3i size = cell.hi - cell.lo;
  return std::uint64_t(size.x()) * std::uint64_t(size.y()) * std::uint64_t(size.z());
}

// Voxels of a leaf, copied as coordinate arrays.
void CopyVoxels(const LeafVoxels& from, int n, LeafVoxels* to) {
  to->Resize(std::size_t(n));
  std::memcpy(to->i.data(), from.i.data(), sizeof(std::int32_t) * std::size_t(n));
  std::memcpy(to->j.data(), from.j.data(), sizeof(std::int32_t) * std::size_t(n));
  std::memcpy(to->k.data(), from.k.data(), sizeof(std::int32_t) * std::size_t(n));
}

// The voxels of `before` (n of them) missing from `kept` (m, a subsequence of `before` in
// the same order, as KeepSurvivors leaves it), into *out; returns how many.
int Removed(const LeafVoxels& before, int n, const LeafVoxels& kept, int m, LeafVoxels* out) {
  out->Resize(std::size_t(n));
  int removed = 0;
  for (int a = 0, b = 0; a < n; ++a) {
    if (b < m && kept.i[b] == before.i[a] && kept.j[b] == before.j[a] && kept.k[b] == before.k[a]) {
      ++b;
      continue;
    }
    out->i[removed] = before.i[a];
    out->j[removed] = before.j[a];
    out->k[removed] = before.k[a];
    ++removed;
  }
  return removed;
}

class SoleCarver {
 public:
  struct Counts {
    std::vector<std::uint64_t> alone;
    std::uint64_t survivors = 0;
  };

  SoleCarver(const std::vector<CarvingView>& views, const SfsOptions& options)
      : views_(views), options_(options), cells_(options), grid_in_views_(GridInViews(views, options.grid)) {}

  // `active`: the views that straddle the cell; `sole`: the view that rejects all of it,
  // or -1. Views outside `active` (other than `sole`) keep all of it.
  void Carve(const Cell& cell, const std::vector<int>& active, int sole, int depth,
             std::vector<std::vector<std::pair<float, int>>>* scratch, Counts* counts) const {
    if ((cell.hi - cell.lo).maxCoeff() <= options_.leaf_cell_voxels) return CountLeaf(cell, active, sole, counts);
    if (int(scratch->size()) <= depth) scratch->resize(std::size_t(depth) + 1);
    std::vector<std::pair<float, int>>& by_fill = (*scratch)[std::size_t(depth)];
    by_fill.clear();
    for (const int v : active) {
      float fill = 1.0f;
      const Verdict verdict = cells_.Classify(views_[std::size_t(v)], cell, &fill);
      if (verdict == Verdict::kStraddle) {
        by_fill.emplace_back(fill, v);
      } else if (verdict == Verdict::kCarved) {
        if (sole >= 0) return;  // a second view rejects the whole cell
        sole = v;
      }
    }
    if (by_fill.empty()) {
      if (sole >= 0) {
        counts->alone[std::size_t(sole)] += Volume(cell);
      } else {
        counts->survivors += Volume(cell);
      }
      return;
    }
    // Emptiest views first, as in CarveHierarchical: the two views that reject a child
    // are then usually the first two it meets. The copy keeps the list valid while deeper
    // levels reuse the scratch buffers.
    std::sort(by_fill.begin(), by_fill.end());
    std::vector<int> children_active;
    children_active.reserve(by_fill.size());
    for (const auto& fv : by_fill) children_active.push_back(fv.second);
    Cell children[8];
    const int count = SplitCell(cell, children);
    for (int c = 0; c < count; ++c) Carve(children[c], children_active, sole, depth + 1, scratch, counts);
  }

 private:
  // Keeps the voxels of *voxels (n) that survive the views active[from, to); returns how
  // many.
  int KeepThrough(const Cell& cell, const std::vector<int>& active, std::size_t from, std::size_t to,
                  LeafVoxels* voxels, int n) const {
    const int span = (cell.hi - cell.lo).maxCoeff() - 1;
    for (std::size_t a = from; a < to && n > 0; ++a) {
      const int v = active[a];
      const GridInView& in_view = grid_in_views_[std::size_t(v)];
      n = KeepSurvivors(views_[std::size_t(v)], in_view, options_.outside_image_carves, options_.voxel_test,
                        voxels->i.data(), voxels->j.data(), voxels->k.data(), n, nullptr,
                        span <= in_view.filter.max_offset);
    }
    return n;
  }

  // A leaf voxel by voxel, with the carver's exact voxel test. With a sole rejecting view,
  // what survives the others is its alone. Otherwise the views go in turn: the voxels a
  // view rejects survived the views before it, so those that survive the views after it
  // are its alone.
  void CountLeaf(const Cell& cell, const std::vector<int>& active, int sole, Counts* counts) const {
    thread_local LeafVoxels alive, before, rejected;
    int live = FillLeaf(cell, &alive);
    if (sole >= 0) {
      counts->alone[std::size_t(sole)] += std::uint64_t(KeepThrough(cell, active, 0, active.size(), &alive, live));
      return;
    }
    for (std::size_t a = 0; a < active.size() && live > 0; ++a) {
      CopyVoxels(alive, live, &before);
      const int kept = KeepThrough(cell, active, a, a + 1, &alive, live);
      const int removed = Removed(before, live, alive, kept, &rejected);
      counts->alone[std::size_t(active[a])] +=
          std::uint64_t(KeepThrough(cell, active, a + 1, active.size(), &rejected, removed));
      live = kept;
    }
    counts->survivors += std::uint64_t(live);
  }

  static int FillLeaf(const Cell& cell, LeafVoxels* voxels) {
    voxels->Resize(std::size_t(Volume(cell)));
    int n = 0;
    for (int k = cell.lo.z(); k < cell.hi.z(); ++k)
      for (int j = cell.lo.y(); j < cell.hi.y(); ++j)
        for (int i = cell.lo.x(); i < cell.hi.x(); ++i, ++n) {
          voxels->i[std::size_t(n)] = i;
          voxels->j[std::size_t(n)] = j;
          voxels->k[std::size_t(n)] = k;
        }
    return n;
  }

  const std::vector<CarvingView>& views_;
  const SfsOptions& options_;
  const CellClassifier cells_;
  const std::vector<GridInView> grid_in_views_;
};

}  // namespace

SoleCarving CountSoleCarving(const std::vector<CarvingView>& views, const SfsOptions& options,
                             const ProgressCallback& progress) {
  options.Check();
  if (views.empty()) ThrowInputError("no views to carve with; give at least one image");
  const VoxelGrid& g = options.grid;
  const int s = options.top_cell_voxels;
  const Eigen::Vector3i cells = (g.dims.array() + s - 1) / s;
  const std::size_t cell_count = std::size_t(cells.x()) * std::size_t(cells.y()) * std::size_t(cells.z());
  const std::vector<int> order = CarvingOrder(views);
  const SoleCarver carver(views, options);
  tbb::enumerable_thread_specific<SoleCarver::Counts> per_thread([&] {
    SoleCarver::Counts counts;
    counts.alone.assign(views.size(), 0);
    return counts;
  });
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cell_count, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::vector<std::pair<float, int>>> scratch;
    SoleCarver::Counts& counts = per_thread.local();
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      const Eigen::Vector3i ci(int(c % std::size_t(cells.x())),
                               int((c / std::size_t(cells.x())) % std::size_t(cells.y())),
                               int(c / (std::size_t(cells.x()) * std::size_t(cells.y()))));
      Cell cell;
      cell.lo = ci * s;
      cell.hi = (cell.lo.array() + s).min(g.dims.array()).matrix();
      carver.Carve(cell, order, -1, 0, &scratch, &counts);
      ReportProgress(progress, "view check", ++done, cell_count);
    }
  });
  SoleCarving result;
  result.carved_alone.assign(views.size(), 0);
  for (const SoleCarver::Counts& counts : per_thread) {
    for (std::size_t v = 0; v < views.size(); ++v) result.carved_alone[v] += counts.alone[v];
    result.survivors += counts.survivors;
  }
  return result;
}

}  // namespace panicle3d::carving
