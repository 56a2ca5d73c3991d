#include "panicle3d/traits/panicle_instances.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <numeric>

#include <Eigen/Eigenvalues>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"
#include "panicle3d/segmentation3d/voxel_neighbours.h"
#include "panicle3d/traits/union_find.h"
#include "panicle3d/traits/voxel_cells.h"
#include "panicle3d/traits/voxel_geodesic.h"

namespace panicle3d::traits {
namespace {

constexpr std::uint32_t kNone = ~std::uint32_t(0);

// The SRM with its PM flags and 26-neighbour rows.
struct PlantGraph {
  const carving::Occupancy& srm;
  const std::vector<std::uint8_t>& pm;
  segmentation3d::VoxelNeighbours rows;

  Eigen::Vector3d Centre(std::uint32_t v) const {
    const Eigen::Vector3i c = srm.grid.Coordinates(srm.indices[v]);
    return srm.grid.Centre(c.x(), c.y(), c.z());
  }
  template <typename Visit>
  void ForNeighbours(std::uint32_t v, Visit&& visit) const {
    for (std::uint64_t e = rows.offsets[v]; e < rows.offsets[v + 1]; ++e) visit(rows.targets[e]);
  }
  Eigen::Vector3d Centroid(const std::vector<std::uint32_t>& voxels) const {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const std::uint32_t v : voxels) sum += Centre(v);
    return sum / double(voxels.size());
  }
};

// `voxels` in 26-connected clusters, ordered by their first voxel.
std::vector<std::vector<std::uint32_t>> Clusters(const PlantGraph& g, const std::vector<std::uint32_t>& voxels) {
  std::vector<std::uint32_t> local(g.srm.indices.size(), kNone);
  for (std::uint32_t n = 0; n < voxels.size(); ++n) local[voxels[n]] = n;
  UnionFind uf(voxels.size());
  for (std::uint32_t n = 0; n < voxels.size(); ++n) {
    g.ForNeighbours(voxels[n], [&](std::uint32_t u) {
      if (local[u] != kNone) uf.Join(n, local[u]);
    });
  }
  std::vector<std::uint32_t> cluster_of(voxels.size(), kNone);
  std::vector<std::vector<std::uint32_t>> clusters;
  for (std::uint32_t n = 0; n < voxels.size(); ++n) {
    std::uint32_t& c = cluster_of[uf.Find(n)];
    if (c == kNone) c = std::uint32_t(clusters.size()), clusters.emplace_back();
    clusters[c].push_back(voxels[n]);
  }
  return clusters;
}

// PM voxels entered from the plant below them: a non-PM voxel among their lower nine
// neighbours.
std::vector<std::uint32_t> EntryContacts(const PlantGraph& g) {
  std::vector<std::uint32_t> contacts;
  for (std::uint32_t v = 0; v < g.srm.indices.size(); ++v) {
    if (!g.pm[v]) continue;
    const int z = g.srm.grid.Coordinates(g.srm.indices[v]).z();
    bool entered = false;
    g.ForNeighbours(v,
                    [&](std::uint32_t u) { entered |= !g.pm[u] && g.srm.grid.Coordinates(g.srm.indices[u]).z() < z; });
    if (entered) contacts.push_back(v);
  }
  return contacts;
}

// The non-PM voxels reached from the voxels `from` through non-PM voxels within
// `radius_mm` of `centre` (`stamp`: scratch marks, a new `probe` value per call).
std::vector<std::uint32_t> ProbePlant(const PlantGraph& g, const std::vector<std::uint32_t>& from,
                                      const Eigen::Vector3d& centre, double radius_mm, std::uint32_t probe,
                                      std::vector<std::uint32_t>* stamp) {
  constexpr std::size_t kMaxProbe = 50000;  // a probe this large is no culm anyway
  std::vector<std::uint32_t> found;
  auto visit = [&](std::uint32_t u) {
    if (g.pm[u] || (*stamp)[u] == probe || found.size() >= kMaxProbe) return;
    if ((g.Centre(u) - centre).norm() > radius_mm) return;
    (*stamp)[u] = probe;
    found.push_back(u);
  };
  for (const std::uint32_t v : from) g.ForNeighbours(v, visit);
  for (std::size_t k = 0; k < found.size(); ++k) g.ForNeighbours(found[k], visit);
  return found;
}

// Mean, principal spreads (ascending) and main axis (pointing up) of voxel centres.
struct Principal {
  Eigen::Vector3d mean, spread, axis;
};
Principal PrincipalAxes(const PlantGraph& g, const std::vector<std::uint32_t>& voxels) {
  Principal p{g.Centroid(voxels), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()};
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const std::uint32_t v : voxels) {
    const Eigen::Vector3d d = g.Centre(v) - p.mean;
    scatter += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pca(scatter);  // eigenvalues ascending
  p.spread = pca.eigenvalues();
  p.axis = pca.eigenvectors().col(2);
  if (p.axis.z() < 0) p.axis = -p.axis;
  return p;
}

// Whether the plant probed beside a contact is the top of a culm (panicle_instances.h,
// step 2).
bool IsCulmTop(const PlantGraph& g, const std::vector<std::uint32_t>& probed, const Eigen::Vector3d& contact,
               const PanicleInstanceOptions& o) {
  if (probed.size() < 4) return false;
  const Principal p = PrincipalAxes(g, probed);
  if (!(p.spread(2) > 0)) return false;
  const double linearity = 1.0 - p.spread(1) / p.spread(2);
  // A voxel is a cube, not its centre: its own spread (edge^2 / 12 per axis) keeps a culm
  // one or two voxels across round on a coarse grid.
  const double cube = double(probed.size()) * g.srm.grid.voxel_mm * g.srm.grid.voxel_mm / 12.0;
  if (p.spread(0) + cube < o.culm_roundness * (p.spread(1) + cube)) return false;  // flat: a blade
  const double tilt_deg = std::acos(std::min(1.0, p.axis.z())) * 180.0 / M_PI;
  return linearity >= o.culm_linearity && tilt_deg <= o.culm_tilt_deg &&
         p.mean.z() <= contact.z() - o.culm_probe_mm / 4;
}

// The necks: clusters of the entry contacts beside a culm top, those closer than
// neck_merge_mm joined.
std::vector<std::vector<std::uint32_t>> FindNecks(const PlantGraph& g, const PanicleInstanceOptions& o) {
  std::vector<std::uint32_t> stamp(g.srm.indices.size(), kNone), culm_tops;
  for (const std::uint32_t c : EntryContacts(g)) {
    if (IsCulmTop(g, ProbePlant(g, {c}, g.Centre(c), o.culm_probe_mm, c, &stamp), g.Centre(c), o)) {
      culm_tops.push_back(c);
    }
  }
  const std::vector<std::vector<std::uint32_t>> necks = Clusters(g, culm_tops);
  std::vector<Eigen::Vector3d> centres;
  for (const auto& neck : necks) centres.push_back(g.Centroid(neck));
  UnionFind uf(necks.size());
  for (std::uint32_t a = 0; a < necks.size(); ++a) {
    for (std::uint32_t b = a + 1; b < necks.size(); ++b) {
      if ((centres[a] - centres[b]).norm() < o.neck_merge_mm) uf.Join(b, a);
    }
  }
  std::vector<std::vector<std::uint32_t>> merged;
  std::vector<std::uint32_t> slot(necks.size(), kNone);
  for (std::uint32_t a = 0; a < necks.size(); ++a) {
    std::uint32_t& s = slot[uf.Find(a)];
    if (s == kNone) s = std::uint32_t(merged.size()), merged.emplace_back();
    merged[s].insert(merged[s].end(), necks[a].begin(), necks[a].end());
  }
  // A culm runs on down from its neck; a stretch of plant between two pieces of PM (a
  // panicle the 2D masks missed in part) ends within the culm depth.
  std::vector<std::vector<std::uint32_t>> necks_on_culms;
  for (std::uint32_t a = 0; a < merged.size(); ++a) {
    std::sort(merged[a].begin(), merged[a].end());
    const Eigen::Vector3d centre = g.Centroid(merged[a]);
    const auto probe = std::uint32_t(g.srm.indices.size()) + a;
    double lowest = centre.z();
    for (const std::uint32_t v : ProbePlant(g, merged[a], centre, o.culm_depth_mm, probe, &stamp)) {
      lowest = std::min(lowest, g.Centre(v).z());
    }
    if (lowest <= centre.z() - 0.75 * o.culm_depth_mm) necks_on_culms.push_back(std::move(merged[a]));
  }
  return necks_on_culms;
}

// Labels every cell by the seed it is nearest to along the cells: the necks' cells, then
// the cells each neck claims (`claims[s]`, where no neck's own cell is), then the lowest
// cell of each part they do not reach (which `seeds` gains).
std::vector<std::uint32_t> GrowFromSeeds(const VoxelCells& cells, const std::vector<std::vector<std::uint32_t>>& claims,
                                         std::vector<std::vector<std::uint32_t>>* seeds) {
  const std::size_t n = cells.cells.indices.size();
  std::vector<std::uint32_t> source_of(n, kNone), sources;
  for (const bool claimed : {false, true}) {
    for (std::uint32_t s = 0; s < seeds->size(); ++s) {
      for (const std::uint32_t c : claimed ? claims[s] : (*seeds)[s]) {
        if (source_of[c] == kNone) source_of[c] = s, sources.push_back(c);
      }
    }
  }
  VoxelGeodesic geodesic(cells.cells.grid, cells.cells.indices, cells.rows);
  geodesic.Grow(sources, 0);
  // Ascending indices run upwards (z is the slowest axis): the first unreached cell of a
  // part is one of its lowest.
  for (std::uint32_t c = 0; c < n; ++c) {
    if (geodesic.distance()[c] != kUnreached) continue;
    source_of[c] = std::uint32_t(seeds->size());
    seeds->push_back({c});
    geodesic.Grow({c}, 0);
  }
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  const std::vector<std::uint32_t>& d = geodesic.distance();
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return d[a] < d[b]; });
  for (const std::uint32_t c : order) {  // a parent is nearer than its child
    const std::uint32_t p = geodesic.parent()[c];
    if (p != c) source_of[c] = source_of[p];
  }
  return source_of;
}

// The instance the cells `members` touch most, counted in cell contacts (kNone: none).
std::uint32_t MostTouched(const VoxelCells& cells, std::uint32_t self, const std::vector<std::uint32_t>& members,
                          const std::vector<std::uint32_t>& label, UnionFind* joined) {
  std::map<std::uint32_t, std::uint64_t> contacts;
  for (const std::uint32_t c : members) {
    for (std::uint64_t e = cells.rows.offsets[c]; e < cells.rows.offsets[c + 1]; ++e) {
      const std::uint32_t b = joined->Find(label[cells.rows.targets[e]]);
      if (b != self) ++contacts[b];
    }
  }
  std::uint32_t best = kNone;
  std::uint64_t most = 0;
  for (const auto& [b, count] : contacts) {  // ascending: ties go to the lower
    if (count > most) best = b, most = count;
  }
  return best;
}

// The large instance holding the cell nearest to the centroid of `members`.
std::uint32_t NearestLarge(const VoxelCells& cells, const std::vector<std::uint32_t>& members,
                           const std::vector<std::vector<std::uint32_t>>& cells_of, const std::vector<bool>& large) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const std::uint32_t c : members) centroid += cells.centroid[c];
  centroid /= double(members.size());
  std::uint32_t best = kNone;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::uint32_t b = 0; b < cells_of.size(); ++b) {
    if (!large[b]) continue;
    for (const std::uint32_t c : cells_of[b]) {
      const double d2 = (cells.centroid[c] - centroid).squaredNorm();
      if (d2 < best_d2) best_d2 = d2, best = b;
    }
  }
  return best;
}

// Instances below `min_voxels` join the one they touch most, else the nearest large
// one; smallest first. With no large instance at all, all stay.
void JoinSmall(const VoxelCells& cells, std::size_t instances, std::uint64_t min_voxels,
               std::vector<std::uint32_t>* label) {
  std::vector<std::vector<std::uint32_t>> cells_of(instances);
  std::vector<std::uint64_t> voxels(instances, 0);
  for (std::uint32_t c = 0; c < label->size(); ++c) {
    cells_of[(*label)[c]].push_back(c);
    voxels[(*label)[c]] += cells.voxel_count[c];
  }
  std::vector<bool> large(instances);
  std::vector<std::uint32_t> small;
  for (std::uint32_t b = 0; b < instances; ++b) {
    large[b] = voxels[b] >= min_voxels;
    if (!large[b] && !cells_of[b].empty()) small.push_back(b);
  }
  if (std::none_of(large.begin(), large.end(), [](bool l) { return l; })) return;
  std::stable_sort(small.begin(), small.end(), [&](std::uint32_t a, std::uint32_t b) { return voxels[a] < voxels[b]; });
  UnionFind joined(instances);
  for (const std::uint32_t s : small) {
    std::uint32_t target = MostTouched(cells, s, cells_of[s], *label, &joined);
    if (target == kNone) target = NearestLarge(cells, cells_of[s], cells_of, large);
    joined.parent[s] = joined.Find(target);
  }
  for (std::uint32_t& b : *label) b = joined.Find(b);
}

// Each neck's cells (positions in `cells`); `pm` lists the PM's SRM positions.
std::vector<std::vector<std::uint32_t>> NeckCells(const std::vector<std::vector<std::uint32_t>>& necks,
                                                  const std::vector<std::uint32_t>& pm, const VoxelCells& cells) {
  std::vector<std::vector<std::uint32_t>> seeds;
  for (const auto& neck : necks) {
    std::vector<std::uint32_t> at;
    for (const std::uint32_t v : neck) {
      at.push_back(cells.cell_of[std::size_t(std::lower_bound(pm.begin(), pm.end(), v) - pm.begin())]);
    }
    std::sort(at.begin(), at.end());
    at.erase(std::unique(at.begin(), at.end()), at.end());
    seeds.push_back(at);
  }
  return seeds;
}

// The PM cells on the culm's axis within `head_start_mm` above the neck, up to the first
// gap of more than `bridge_mm`: a rachis starts by continuing its culm, so its panicle
// claims them before any neighbour's front. The axis is the culm's top, probed below the
// neck as for a culm top.
std::vector<std::uint32_t> HeadStart(const PlantGraph& g, const std::vector<std::uint32_t>& neck,
                                     const VoxelCells& cells, const PanicleInstanceOptions& o,
                                     std::vector<std::uint32_t>* stamp, std::uint32_t probe) {
  const Eigen::Vector3d centre = g.Centroid(neck);
  const std::vector<std::uint32_t> culm = ProbePlant(g, neck, centre, o.culm_probe_mm, probe, stamp);
  const Eigen::Vector3d axis = culm.size() >= 4 ? PrincipalAxes(g, culm).axis : Eigen::Vector3d::UnitZ();
  std::vector<std::uint32_t> claimed;
  const double step = 0.5 * cells.cells.grid.voxel_mm;
  double gap = 0;
  for (double t = 0; t <= o.head_start_mm && gap <= o.bridge_mm; t += step) {
    const Eigen::Vector3i c = cells.cells.grid.VoxelOf(centre + t * axis);
    if (!cells.cells.grid.Contains(c)) break;
    const std::uint64_t index = cells.cells.grid.Index(c.x(), c.y(), c.z());
    const auto at = std::lower_bound(cells.cells.indices.begin(), cells.cells.indices.end(), index);
    if (at == cells.cells.indices.end() || *at != index) {
      gap += step;
      continue;
    }
    gap = 0;
    claimed.push_back(std::uint32_t(at - cells.cells.indices.begin()));
  }
  return claimed;
}

// Numbers the surviving instances in the order of their lowest cell, and labels the PM
// voxels by their cells. A neck's voxels are those in cells its instance kept (another
// neck's front may have taken some); an instance that kept none, or grew from an
// unseeded part, has its lowest cell's voxels as its neck.
PanicleInstances Number(const PlantGraph& g, const std::vector<std::uint32_t>& pm, const VoxelCells& cells,
                        const std::vector<std::vector<std::uint32_t>>& necks, const std::vector<std::uint32_t>& label) {
  std::map<std::uint32_t, std::uint32_t> lowest_cell;  // per surviving seed; cells ascend
  for (std::uint32_t c = 0; c < label.size(); ++c) lowest_cell.emplace(label[c], c);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> order;  // (lowest cell, seed): no ties
  for (const auto& [seed, cell] : lowest_cell) order.emplace_back(cell, seed);
  std::sort(order.begin(), order.end());
  std::map<std::uint32_t, std::uint32_t> id_of;
  PanicleInstances result;
  for (const auto& [cell, seed] : order) {
    id_of[seed] = ++result.count;
    std::vector<std::uint32_t> neck;
    if (seed < necks.size()) {
      for (const std::uint32_t v : necks[seed]) {
        const auto at = std::size_t(std::lower_bound(pm.begin(), pm.end(), v) - pm.begin());
        if (label[cells.cell_of[at]] == seed) neck.push_back(v);
      }
    }
    result.seeded += !neck.empty();
    if (neck.empty()) {
      for (std::uint32_t i = 0; i < pm.size(); ++i) {
        if (cells.cell_of[i] == cell) neck.push_back(pm[i]);
      }
    }
    result.neck_mm.push_back(g.Centroid(neck));
    result.neck_voxels.push_back(std::move(neck));
  }
  result.srm_panicle.assign(g.srm.indices.size(), 0);
  for (std::uint32_t i = 0; i < pm.size(); ++i) result.srm_panicle[pm[i]] = id_of[label[cells.cell_of[i]]];
  return result;
}

}  // namespace

void PanicleInstanceOptions::Declare(OptionSet& set) {
  set.Number("culm_probe_mm", &culm_probe_mm,
             "panicle instances: how far beside a PM contact the plant is probed for the top of a culm (a neck), mm")
      .Min(0, true);
  set.Number("culm_linearity", &culm_linearity,
             "panicle instances: elongation a culm top needs, 1 - second/first principal spread")
      .Min(0, false)
      .Max(1, false);
  set.Number("culm_roundness", &culm_roundness,
             "panicle instances: roundness a culm top needs, smallest / second principal spread (a leaf is flat)")
      .Min(0, false)
      .Max(1, false);
  set.Number("culm_tilt_deg", &culm_tilt_deg,
             "panicle instances: largest angle between a culm top and the turntable axis, degrees")
      .Min(0, false)
      .Max(90, false);
  set.Number("culm_depth_mm", &culm_depth_mm,
             "panicle instances: a neck's culm runs on down at least three quarters of this below it, mm")
      .Min(0, true);
  set.Number("head_start_mm", &head_start_mm,
             "panicle instances: a panicle claims the PM on its culm's axis this far above its neck first, mm")
      .Min(0, false);
  set.Number("neck_merge_mm", &neck_merge_mm, "panicle instances: necks closer than this are one neck, mm")
      .Min(0, false);
  set.Number("bridge_mm", &bridge_mm,
             "panicle instances: pieces of one panicle up to about this far apart stay connected (cells of this "
             "size), mm")
      .Min(0, false);
  set.Number("min_panicle_mm3", &min_volume_mm3,
             "panicle instances: a piece of PM smaller than this joins the panicle it touches or is nearest, mm^3")
      .Min(0, false);
}

void PanicleInstanceOptions::Check() const { CheckDeclaredRanges(*this); }

PanicleInstances SeparatePanicles(const carving::Occupancy& srm, const std::vector<std::uint8_t>& srm_is_panicle,
                                  const PanicleInstanceOptions& options) {
  options.Check();
  if (srm_is_panicle.size() != srm.indices.size()) {
    ThrowInternalError("SeparatePanicles: {} panicle flags for {} SRM voxels", srm_is_panicle.size(),
                       srm.indices.size());
  }
  const PlantGraph g{srm, srm_is_panicle, segmentation3d::Neighbours26(srm)};
  const std::vector<std::vector<std::uint32_t>> necks = FindNecks(g, options);
  std::vector<std::uint32_t> pm;  // SRM positions
  carving::Occupancy pm_voxels{srm.grid, {}};
  for (std::uint32_t v = 0; v < srm.indices.size(); ++v) {
    if (srm_is_panicle[v]) pm.push_back(v), pm_voxels.indices.push_back(srm.indices[v]);
  }
  const VoxelCells cells =
      GroupIntoCells(srm.grid, pm_voxels.indices, CellVoxels(options.bridge_mm, srm.grid.voxel_mm));
  std::vector<std::vector<std::uint32_t>> seeds = NeckCells(necks, pm, cells), claims(necks.size());
  if (options.head_start_mm > 0) {
    std::vector<std::uint32_t> stamp(srm.indices.size(), kNone);
    for (std::uint32_t a = 0; a < necks.size(); ++a) claims[a] = HeadStart(g, necks[a], cells, options, &stamp, a);
  }
  std::vector<std::uint32_t> label = GrowFromSeeds(cells, claims, &seeds);
  JoinSmall(cells, seeds.size(), std::uint64_t(std::ceil(options.min_volume_mm3 / std::pow(srm.grid.voxel_mm, 3))),
            &label);
  return Number(g, pm, cells, necks, label);
}

}  // namespace panicle3d::traits
