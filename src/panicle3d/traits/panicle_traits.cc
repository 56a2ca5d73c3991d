#include "panicle3d/traits/panicle_traits.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"
#include "panicle3d/segmentation3d/voxel_neighbours.h"
#include "panicle3d/traits/convex_hull.h"
#include "panicle3d/traits/union_find.h"
#include "panicle3d/traits/voxel_cells.h"
#include "panicle3d/traits/voxel_geodesic.h"

namespace panicle3d::traits {
namespace {

constexpr std::uint32_t kNone = ~std::uint32_t(0);
const double kNan = std::numeric_limits<double>::quiet_NaN();

// The PM as a voxel set of its own, with each voxel's panicle, on the cells the instances
// were grown on (each cell holds one panicle's voxels).
struct PanicleVoxels {
  carving::Occupancy pm;
  std::vector<std::uint32_t> label;  // per PM voxel
  VoxelCells cells;
  std::vector<std::uint32_t> cell_label;                     // per cell
  std::vector<std::vector<std::uint32_t>> voxels, cells_of;  // element k - 1: panicle k's PM voxels, cells

  Eigen::Vector3d Centre(std::uint32_t v) const {
    const Eigen::Vector3i c = pm.grid.Coordinates(pm.indices[v]);
    return pm.grid.Centre(c.x(), c.y(), c.z());
  }
};

PanicleVoxels CollectPanicleVoxels(const carving::Occupancy& srm, const PanicleInstances& instances, int cell_voxels) {
  PanicleVoxels p;
  p.pm.grid = srm.grid;
  p.voxels.resize(instances.count);
  p.cells_of.resize(instances.count);
  for (std::size_t i = 0; i < srm.indices.size(); ++i) {
    const std::uint32_t k = instances.srm_panicle[i];
    if (k == 0) continue;
    p.voxels[k - 1].push_back(std::uint32_t(p.pm.indices.size()));
    p.pm.indices.push_back(srm.indices[i]);
    p.label.push_back(k);
  }
  p.cells = GroupIntoCells(p.pm.grid, p.pm.indices, cell_voxels);
  p.cell_label.assign(p.cells.cells.indices.size(), 0);
  for (std::size_t v = 0; v < p.label.size(); ++v) p.cell_label[p.cells.cell_of[v]] = p.label[v];
  for (std::uint32_t c = 0; c < p.cell_label.size(); ++c) p.cells_of[p.cell_label[c] - 1].push_back(c);
  return p;
}

// Pieces of the level sets of one panicle's geodesic distance over its cells, and how
// they link (panicle_traits.h): piece_of[n] for the n-th reached cell.
struct LevelSets {
  std::vector<std::uint32_t> piece_of, bin, parent;
  std::vector<Eigen::Vector3d> centroid;
};

// `reached`: the panicle's cells reached from the neck; `local`: their position in
// `reached` (kNone for every other cell).
LevelSets CutLevelSets(const VoxelCells& cells, const std::vector<std::uint32_t>& reached,
                       const std::vector<std::uint32_t>& local, const std::vector<std::uint32_t>& distance,
                       std::uint32_t bin_units) {
  UnionFind uf(reached.size());
  auto bin_of = [&](std::uint32_t c) { return distance[c] / bin_units; };
  for (std::uint32_t n = 0; n < reached.size(); ++n) {
    const std::uint32_t c = reached[n];
    for (std::uint64_t e = cells.rows.offsets[c]; e < cells.rows.offsets[c + 1]; ++e) {
      const std::uint32_t u = cells.rows.targets[e];
      if (local[u] != kNone && bin_of(u) == bin_of(c)) uf.Join(n, local[u]);
    }
  }
  LevelSets sets;
  sets.piece_of.assign(reached.size(), kNone);
  std::vector<std::uint32_t> piece_of_root(reached.size(), kNone);
  std::vector<double> weight;
  for (std::uint32_t n = 0; n < reached.size(); ++n) {
    std::uint32_t& piece = piece_of_root[uf.Find(n)];
    if (piece == kNone) {
      piece = std::uint32_t(sets.bin.size());
      sets.bin.push_back(bin_of(reached[n]));
      sets.centroid.push_back(Eigen::Vector3d::Zero());
      weight.push_back(0);
    }
    sets.piece_of[n] = piece;
    const double voxels = cells.voxel_count[reached[n]];
    sets.centroid[piece] += voxels * cells.centroid[reached[n]];
    weight[piece] += voxels;
  }
  for (std::size_t k = 0; k < weight.size(); ++k) sets.centroid[k] /= weight[k];
  return sets;
}

// Each piece's parent: the piece one level set lower that it touches most (ties: the
// lower piece id); the pieces of the first level set are their own parents.
void LinkLevelSets(const VoxelCells& cells, const std::vector<std::uint32_t>& reached,
                   const std::vector<std::uint32_t>& local, LevelSets* sets) {
  std::vector<std::map<std::uint32_t, std::uint32_t>> touches(sets->bin.size());
  for (std::uint32_t n = 0; n < reached.size(); ++n) {
    const std::uint32_t a = sets->piece_of[n];
    for (std::uint64_t e = cells.rows.offsets[reached[n]]; e < cells.rows.offsets[reached[n] + 1]; ++e) {
      const std::uint32_t u = local[cells.rows.targets[e]];
      if (u == kNone) continue;
      const std::uint32_t b = sets->piece_of[u];
      if (sets->bin[b] + 1 == sets->bin[a]) ++touches[a][b];
    }
  }
  sets->parent.resize(sets->bin.size());
  for (std::uint32_t a = 0; a < sets->bin.size(); ++a) {
    sets->parent[a] = a;
    std::uint32_t most = 0;
    for (const auto& [b, count] : touches[a]) {
      if (count > most) sets->parent[a] = b, most = count;
    }
  }
}

// Primary branches: subtrees off the rachis chain reaching `min_bins` level sets beyond
// their attachment.
int CountBranches(const LevelSets& sets, const std::vector<bool>& on_rachis, std::uint32_t min_bins) {
  std::vector<std::uint32_t> subtree(sets.bin.size(), kNone);
  std::vector<std::uint32_t> reach(sets.bin.size(), 0);
  for (std::uint32_t a = 0; a < sets.bin.size(); ++a) {
    if (on_rachis[a]) continue;
    std::uint32_t r = a;
    while (!on_rachis[sets.parent[r]] && sets.parent[r] != r) r = sets.parent[r];
    if (sets.parent[r] == r) continue;  // a piece never linked to the rachis
    subtree[a] = r;
    reach[r] = std::max(reach[r], sets.bin[a] - sets.bin[sets.parent[r]]);
  }
  int branches = 0;
  for (std::uint32_t r = 0; r < sets.bin.size(); ++r) branches += subtree[r] == r && reach[r] >= min_bins;
  return branches;
}

// Laplacian smoothing with fixed ends: the level-set centroids swing from side to side as
// branches join and leave a level set, which a polyline through them turns into length.
std::vector<Eigen::Vector3d> Smoothed(std::vector<Eigen::Vector3d> line, int passes) {
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<Eigen::Vector3d> next = line;
    for (std::size_t i = 1; i + 1 < line.size(); ++i) next[i] = 0.25 * line[i - 1] + 0.5 * line[i] + 0.25 * line[i + 1];
    line.swap(next);
  }
  return line;
}

double PolylineLength(const std::vector<Eigen::Vector3d>& line) {
  double length = 0;
  for (std::size_t i = 1; i < line.size(); ++i) length += (line[i] - line[i - 1]).norm();
  return length;
}

struct ShapeInputs {
  const PanicleVoxels* p;
  const std::vector<std::uint32_t>* distance;  // per cell, from the panicle's neck cells
  std::vector<std::uint32_t>* local;           // scratch per cell, all kNone between panicles
  std::uint32_t bin_units, min_bins;
  int smoothing_passes;
};

// The voxel of `cell` (in panicle `k`) farthest from `from`.
Eigen::Vector3d FarthestVoxel(const PanicleVoxels& p, std::uint32_t k, std::uint32_t cell,
                              const Eigen::Vector3d& from) {
  Eigen::Vector3d best = p.cells.centroid[cell];
  double best_d = -1;
  for (const std::uint32_t v : p.voxels[k - 1]) {
    if (p.cells.cell_of[v] != cell) continue;
    const double d = (p.Centre(v) - from).norm();
    if (d > best_d) best_d = d, best = p.Centre(v);
  }
  return best;
}

// Tip, rachis, length, branches and droop of panicle `t->panicle`, from its neck.
void MeasureShape(const ShapeInputs& in, PanicleTraits* t) {
  const PanicleVoxels& p = *in.p;
  std::vector<std::uint32_t> reached;
  for (const std::uint32_t c : p.cells_of[t->panicle - 1]) {
    if ((*in.distance)[c] != kUnreached) reached.push_back(c);
  }
  for (std::uint32_t n = 0; n < reached.size(); ++n) (*in.local)[reached[n]] = n;
  std::uint32_t tip = 0;
  for (std::uint32_t n = 1; n < reached.size(); ++n) {
    if ((*in.distance)[reached[n]] > (*in.distance)[reached[tip]]) tip = n;
  }
  t->tip_mm = FarthestVoxel(p, t->panicle, reached[tip], t->base_mm);
  LevelSets sets = CutLevelSets(p.cells, reached, *in.local, *in.distance, in.bin_units);
  LinkLevelSets(p.cells, reached, *in.local, &sets);
  std::vector<bool> on_rachis(sets.bin.size(), false);
  std::vector<Eigen::Vector3d> chain;
  for (std::uint32_t a = sets.piece_of[tip];; a = sets.parent[a]) {
    on_rachis[a] = true;
    if (sets.bin[a] > 0) chain.push_back(sets.centroid[a]);
    if (sets.parent[a] == a) break;
  }
  t->rachis_mm = {t->base_mm};
  t->rachis_mm.insert(t->rachis_mm.end(), chain.rbegin(), chain.rend());
  t->rachis_mm.push_back(t->tip_mm);
  t->rachis_mm = Smoothed(t->rachis_mm, in.smoothing_passes);
  t->length_mm = PolylineLength(t->rachis_mm);
  t->primary_branches = CountBranches(sets, on_rachis, in.min_bins);
  t->droop_deg = DroopDeg(t->base_mm, t->tip_mm);
  for (const std::uint32_t c : reached) (*in.local)[c] = kNone;
}

double HullVolume(const PanicleVoxels& p, std::uint32_t k) {
  std::vector<Eigen::Vector3f> points;
  points.reserve(p.voxels[k - 1].size());
  for (const std::uint32_t v : p.voxels[k - 1]) points.push_back(p.Centre(v).cast<float>());
  return ConvexHullVolume(points);
}

// Mean colour of each panicle's SSRM voxels.
void MeasureColours(const PanicleVoxels& p, const SurfaceColours& surface, std::vector<PanicleTraits>* traits) {
  std::vector<Eigen::Vector3d> sums(traits->size(), Eigen::Vector3d::Zero());
  std::size_t v = 0;
  for (std::size_t row = 0; surface.indices && row < surface.indices->size(); ++row) {
    while (v < p.pm.indices.size() && p.pm.indices[v] < (*surface.indices)[row]) ++v;
    if (v == p.pm.indices.size()) break;
    if (p.pm.indices[v] != (*surface.indices)[row]) continue;
    const auto& c = (*surface.colours)[row];
    sums[p.label[v] - 1] += Eigen::Vector3d(c[0], c[1], c[2]);
    ++(*traits)[p.label[v] - 1].surface_voxels;
  }
  for (std::size_t k = 0; k < traits->size(); ++k) {
    PanicleTraits& t = (*traits)[k];
    if (t.surface_voxels == 0) {
      t.rgb = Eigen::Vector3d::Constant(kNan);
      t.greenness = kNan;
      continue;
    }
    t.rgb = sums[k] / double(t.surface_voxels);
    const double total = t.rgb.sum();
    t.greenness = total > 0 ? (2 * t.rgb.y() - t.rgb.x() - t.rgb.z()) / total : 0.0;
  }
}

std::uint32_t Units(double mm, double voxel_mm) {
  return std::max<std::uint32_t>(1, std::uint32_t(std::lround(mm / voxel_mm * kChamferUnitsPerVoxel)));
}

}  // namespace

void PanicleTraitOptions::Declare(OptionSet& set) {
  instances.Declare(set);
  set.Number("level_set_mm", &level_set_mm,
             "panicle traits: thickness of the geodesic level sets the rachis and branches are traced through, mm")
      .Min(0, true);
  set.Int("rachis_smoothing", &rachis_smoothing,
          "panicle traits: passes of (1/4, 1/2, 1/4) smoothing of the rachis polyline before its length is taken")
      .Min(0)
      .Max(1000);
  set.Number("min_branch_mm", &min_branch_mm,
             "panicle traits: a primary branch reaches at least this far beyond the rachis, mm")
      .Min(0, false);
}

void PanicleTraitOptions::Check() const {
  instances.Check();
  CheckDeclaredRanges(*this);
}

std::vector<PanicleTraits> MeasurePanicles(const carving::Occupancy& srm, const PanicleInstances& instances,
                                           const SurfaceColours& surface, const PanicleTraitOptions& options) {
  options.Check();
  const double voxel_mm = srm.grid.voxel_mm;
  const int cell_voxels = CellVoxels(options.instances.bridge_mm, voxel_mm);
  const PanicleVoxels p = CollectPanicleVoxels(srm, instances, cell_voxels);
  VoxelGeodesic geodesic(p.cells.cells.grid, p.cells.cells.indices, p.cells.rows);
  std::vector<std::uint32_t> local(p.cells.cells.indices.size(), kNone);
  // A level set at least as thick as the longest cell step, so every piece touches the
  // level set below it.
  const std::uint32_t bin_units = std::max(Units(options.level_set_mm, voxel_mm * cell_voxels), 18u);
  const double bin_mm = bin_units / kChamferUnitsPerVoxel * voxel_mm * cell_voxels;
  const ShapeInputs in{&p,
                       &geodesic.distance(),
                       &local,
                       bin_units,
                       std::uint32_t(std::ceil(options.min_branch_mm / bin_mm)),
                       options.rachis_smoothing};
  std::vector<PanicleTraits> traits(instances.count);
  for (std::uint32_t k = 1; k <= instances.count; ++k) {
    PanicleTraits& t = traits[k - 1];
    t.panicle = k;
    t.voxels = p.voxels[k - 1].size();
    t.volume_mm3 = double(t.voxels) * std::pow(voxel_mm, 3);
    t.base_mm = instances.neck_mm[k - 1];
    std::vector<std::uint32_t> neck;  // the panicle's own cells holding its neck voxels
    for (const std::uint32_t v : instances.neck_voxels[k - 1]) {
      const auto at = std::lower_bound(p.pm.indices.begin(), p.pm.indices.end(), srm.indices[v]);
      const std::uint32_t cell = p.cells.cell_of[std::size_t(at - p.pm.indices.begin())];
      if (p.cell_label[cell] == k) neck.push_back(cell);
    }
    if (neck.empty()) neck.push_back(p.cells_of[k - 1].front());  // its lowest cell
    geodesic.Grow(neck, 0, p.cell_label, k);
    MeasureShape(in, &t);
    t.convex_hull_mm3 = HullVolume(p, k);
  }
  MeasureColours(p, surface, &traits);
  return traits;
}

double DroopDeg(const Eigen::Vector3d& base, const Eigen::Vector3d& tip) {
  const Eigen::Vector3d chord = tip - base;
  return chord.norm() > 0 ? std::acos(std::clamp(chord.z() / chord.norm(), -1.0, 1.0)) * 180.0 / M_PI : 0.0;
}

PlantPanicleSummary SummarisePanicles(const std::vector<PanicleTraits>& panicles) {
  PlantPanicleSummary s;
  s.panicle_count = std::uint32_t(panicles.size());
  if (panicles.empty()) {  // means of nothing are undefined; sums are 0
    s.mean_length_mm = s.sd_length_mm = s.mean_volume_mm3 = kNan;
    s.mean_primary_branches = s.mean_droop_deg = s.mean_greenness = kNan;
    return s;
  }
  double greenness = 0, coloured = 0;
  for (const PanicleTraits& t : panicles) {
    s.mean_length_mm += t.length_mm;
    s.total_volume_mm3 += t.volume_mm3;
    s.total_convex_hull_mm3 += t.convex_hull_mm3;
    s.mean_primary_branches += t.primary_branches;
    s.mean_droop_deg += t.droop_deg;
    if (!std::isnan(t.greenness)) greenness += t.greenness, coloured += 1;
  }
  const double n = double(panicles.size());
  s.mean_length_mm /= n;
  s.mean_volume_mm3 = s.total_volume_mm3 / n;
  s.mean_primary_branches /= n;
  s.mean_droop_deg /= n;
  s.mean_greenness = coloured > 0 ? greenness / coloured : kNan;
  double squares = 0;
  for (const PanicleTraits& t : panicles)
    squares += (t.length_mm - s.mean_length_mm) * (t.length_mm - s.mean_length_mm);
  s.sd_length_mm = panicles.size() > 1 ? std::sqrt(squares / (n - 1)) : 0.0;
  return s;
}

}  // namespace panicle3d::traits
