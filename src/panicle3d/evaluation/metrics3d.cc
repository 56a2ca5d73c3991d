#include "panicle3d/evaluation/metrics3d.h"

#include <algorithm>
#include <cmath>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/evaluation/nearest_neighbours.h"

namespace panicle3d::evaluation {
namespace {

// With `centres_only` (SRM and PM, which panicle3d writes as voxel centres), a point off
// every centre means the clouds were made on another grid: evaluating them on this one would
// give a number with no meaning. Truth voxels may be finer than the grid.
std::vector<std::uint64_t> VoxelIndicesOf(const PointCloud& cloud, const VoxelGrid& grid,
                                          const std::filesystem::path& source, bool centres_only) {
  std::vector<std::uint64_t> indices;
  indices.reserve(cloud.points.size());
  for (const Eigen::Vector3f& p : cloud.points) {
    const Eigen::Vector3i v = grid.VoxelOf(p.cast<double>());
    if (!grid.Contains(v)) {
      ThrowInputError("{}: point ({:.1f}, {:.1f}, {:.1f}) mm is outside the voxel grid; pass the grid the cloud was "
                      "made on (`grid_origin`, `grid_dims`, `voxel_mm`)",
                      source.string(), p.x(), p.y(), p.z());
    }
    // A fifth of a voxel: clouds of another grid (a half or a quarter voxel off) are caught,
    // float coordinates and ASCII with a few decimals from other tools pass.
    if (centres_only &&
        (p.cast<double>() - grid.Centre(v.x(), v.y(), v.z())).cwiseAbs().maxCoeff() > 0.2 * grid.voxel_mm) {
      ThrowInputError("{}: point ({:.3f}, {:.3f}, {:.3f}) mm is not a centre of the {} mm voxels from ({}, {}, {}); "
                      "pass the grid the cloud was made on (`grid_origin`, `grid_dims`, `voxel_mm`)",
                      source.string(), p.x(), p.y(), p.z(), grid.voxel_mm, grid.origin_mm.x(), grid.origin_mm.y(),
                      grid.origin_mm.z());
    }
    indices.push_back(grid.Index(v.x(), v.y(), v.z()));
  }
  return indices;
}

template <typename Label>
std::vector<Label> Transfer(const VoxelGrid& grid, const std::vector<std::uint64_t>& srm,
                            const std::vector<std::uint64_t>& truth_indices, const std::vector<Label>& truth_is_panicle,
                            int max_search_voxels, std::uint64_t* transferred) {
  if (truth_indices.size() != truth_is_panicle.size()) {
    ThrowInternalError("TransferTruthLabels: {} truth voxels but {} labels", truth_indices.size(),
                       truth_is_panicle.size());
  }
  std::vector<Label> labels(srm.size(), 0);
  // Voxels in the truth keep their label (both lists ascending: merge).
  std::vector<std::size_t> outside;
  std::size_t t = 0;
  for (std::size_t i = 0; i < srm.size(); ++i) {
    while (t < truth_indices.size() && truth_indices[t] < srm[i]) ++t;
    if (t < truth_indices.size() && truth_indices[t] == srm[i]) {
      labels[i] = truth_is_panicle[t];
    } else {
      outside.push_back(i);
    }
  }
  if (transferred) *transferred = outside.size();
  if (outside.empty() || truth_indices.empty()) return labels;
  auto centre = [&grid](std::uint64_t index) -> Eigen::Vector3f {
    const Eigen::Vector3i v = grid.Coordinates(index);
    return grid.Centre(v.x(), v.y(), v.z()).cast<float>();
  };
  std::vector<Eigen::Vector3f> references, queries;
  references.reserve(truth_indices.size());
  for (std::uint64_t index : truth_indices) references.push_back(centre(index));
  queries.reserve(outside.size());
  for (std::size_t i : outside) queries.push_back(centre(srm[i]));
  std::vector<std::uint32_t> nearest;
  std::vector<float> squared_distance;
  NearestNeighbours(references, queries, &nearest, &squared_distance);
  const double limit_mm = max_search_voxels * grid.voxel_mm;
  for (std::size_t q = 0; q < outside.size(); ++q) {
    if (double(squared_distance[q]) <= limit_mm * limit_mm) labels[outside[q]] = truth_is_panicle[nearest[q]];
  }
  return labels;
}

double Ratio(std::uint64_t a, std::uint64_t b) { return b == 0 ? 0.0 : double(a) / double(b); }

}  // namespace

std::vector<std::uint64_t> CloudVoxelIndices(const PointCloud& cloud, const VoxelGrid& grid,
                                             const std::filesystem::path& source) {
  return VoxelIndicesOf(cloud, grid, source, true);
}

std::vector<std::uint8_t> TransferTruthLabels(const VoxelGrid& grid, const std::vector<std::uint64_t>& srm,
                                              const std::vector<std::uint64_t>& truth_indices,
                                              const std::vector<std::uint8_t>& truth_is_panicle, int max_search_voxels,
                                              std::uint64_t* transferred) {
  return Transfer(grid, srm, truth_indices, truth_is_panicle, max_search_voxels, transferred);
}

std::vector<std::uint16_t> TransferTruthPanicles(const VoxelGrid& grid, const std::vector<std::uint64_t>& srm,
                                                 const TruthVoxels& truth, int max_search_voxels) {
  return Transfer(grid, srm, truth.indices, truth.panicle, max_search_voxels, nullptr);
}

Metrics3d ComparePanicleLabels(const std::vector<std::uint8_t>& predicted, const std::vector<std::uint8_t>& truth) {
  if (predicted.size() != truth.size()) {
    ThrowInternalError("ComparePanicleLabels: {} predictions for {} truth labels", predicted.size(), truth.size());
  }
  Metrics3d m;
  m.srm_voxels = predicted.size();
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    const bool p = predicted[i] != 0, t = truth[i] != 0;
    m.tp += p && t;
    m.fp += p && !t;
    m.fn += !p && t;
    m.tn += !p && !t;
  }
  m.iou = Ratio(m.tp, m.tp + m.fp + m.fn);
  m.precision = Ratio(m.tp, m.tp + m.fp);
  m.recall = Ratio(m.tp, m.tp + m.fn);
  m.f_measure = m.precision + m.recall > 0 ? 2 * m.precision * m.recall / (m.precision + m.recall) : 0.0;
  return m;
}

TruthVoxels ReadTruthVoxels(const std::filesystem::path& truth_ply, const VoxelGrid& grid) {
  grid.Check();
  const PointCloud truth_cloud = ReadPly(truth_ply);
  const PlyScalarField* label = truth_cloud.FindScalar("label");
  if (!label)
    ThrowInputError("{}: has no 'label' property (0 plant, 1 panicle); use the simulator's truth/voxels.ply",
                    truth_ply.string());
  const PlyScalarField* panicle = truth_cloud.FindScalar("panicle");
  const std::vector<std::uint64_t> truth_unsorted = VoxelIndicesOf(truth_cloud, grid, truth_ply, false);
  std::vector<std::size_t> order(truth_unsorted.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return truth_unsorted[a] < truth_unsorted[b]; });
  // On a coarser grid than the truth's, several truth voxels share one voxel: it is
  // panicle if any of them is.
  TruthVoxels truth;
  truth.grid = grid;
  for (std::size_t i : order) {
    if (label->values[i] != 0 && label->values[i] != 1) {
      ThrowInputError("{}: point {} has label {}; truth labels are 0 (plant) or 1 (panicle)", truth_ply.string(), i,
                      label->values[i]);
    }
    if (panicle && (panicle->values[i] < 0 || panicle->values[i] > 65535 ||
                    (panicle->values[i] != 0) != (label->values[i] != 0))) {
      ThrowInputError("{}: point {} has panicle {} with label {}; a panicle id (1-65535) marks exactly the panicle "
                      "points",
                      truth_ply.string(), i, panicle->values[i], label->values[i]);
    }
    const std::uint8_t is_panicle = label->values[i] != 0;
    // The lowest panicle id among the truth voxels sharing a voxel, as the simulator does.
    const auto id = std::uint16_t(panicle && is_panicle ? panicle->values[i] : 0);
    if (!truth.indices.empty() && truth.indices.back() == truth_unsorted[i]) {
      truth.is_panicle.back() |= is_panicle;
      if (panicle && id != 0 && (truth.panicle.back() == 0 || id < truth.panicle.back())) truth.panicle.back() = id;
    } else {
      truth.indices.push_back(truth_unsorted[i]);
      truth.is_panicle.push_back(is_panicle);
      if (panicle) truth.panicle.push_back(id);
    }
  }
  return truth;
}

Metrics3d EvaluatePanicleFiles(const std::filesystem::path& srm_ply, const std::filesystem::path& pm_ply,
                               const TruthVoxels& truth_voxels) {
  const VoxelGrid& grid = truth_voxels.grid;
  std::vector<std::uint64_t> srm = VoxelIndicesOf(ReadPly(srm_ply), grid, srm_ply, true);
  std::vector<std::uint64_t> pm = VoxelIndicesOf(ReadPly(pm_ply), grid, pm_ply, true);
  std::sort(srm.begin(), srm.end());
  srm.erase(std::unique(srm.begin(), srm.end()), srm.end());
  std::sort(pm.begin(), pm.end());
  pm.erase(std::unique(pm.begin(), pm.end()), pm.end());
  if (srm.empty()) ThrowInputError("{}: the SRM has no points", srm_ply.string());
  std::vector<std::uint8_t> predicted(srm.size(), 0);
  std::size_t p = 0;
  for (std::size_t i = 0; i < srm.size() && p < pm.size(); ++i) {
    if (pm[p] < srm[i]) {
      ThrowInputError("{}: has points that are not in {}; PM must be part of the SRM it was segmented from",
                      pm_ply.string(), srm_ply.string());
    }
    if (pm[p] == srm[i]) {
      predicted[i] = 1;
      ++p;
    }
  }
  if (p < pm.size()) {
    ThrowInputError("{}: has points that are not in {}; PM must be part of the SRM it was segmented from",
                    pm_ply.string(), srm_ply.string());
  }
  std::uint64_t transferred = 0;
  const std::vector<std::uint8_t> truth =
      TransferTruthLabels(grid, srm, truth_voxels.indices, truth_voxels.is_panicle, 32, &transferred);
  Metrics3d m = ComparePanicleLabels(predicted, truth);
  m.labels_transferred = transferred;
  return m;
}

Metrics3d EvaluatePanicleFiles(const std::filesystem::path& srm_ply, const std::filesystem::path& pm_ply,
                               const std::filesystem::path& truth_ply, const VoxelGrid& grid) {
  return EvaluatePanicleFiles(srm_ply, pm_ply, ReadTruthVoxels(truth_ply, grid));
}

nlohmann::json ToJson(const Metrics3d& m) {
  return {{"srm_voxels", m.srm_voxels},
          {"tp", m.tp},
          {"fp", m.fp},
          {"fn", m.fn},
          {"tn", m.tn},
          {"labels_transferred", m.labels_transferred},
          {"iou", m.iou},
          {"precision", m.precision},
          {"recall", m.recall},
          {"f_measure", m.f_measure}};
}

Metrics3d Evaluate3d(const Evaluate3dOptions& options) {
  options.Check();
  // Before the work, not only when writing.
  if (!options.json_path.empty()) CheckWritableFile(options.json_path);
  const Metrics3d m = EvaluatePanicleFiles(options.srm_ply, options.pm_ply, options.truth_ply, options.grid);
  if (!options.json_path.empty()) WriteBytesAtomically(options.json_path, JsonText(ToJson(m)));
  return m;
}

}  // namespace panicle3d::evaluation
