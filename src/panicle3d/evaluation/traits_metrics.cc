#include "panicle3d/evaluation/traits_metrics.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <tuple>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/core/options.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/evaluation/metrics3d.h"
#include "panicle3d/traits/panicle_table.h"

namespace panicle3d::evaluation {
namespace fs = std::filesystem;
namespace {

nlohmann::json ReadJsonFile(const fs::path& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) ThrowInputError("{}: cannot read {}", path.string(), what);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: not valid JSON ({}); {}", path.string(), e.what(), what);
  }
}

// The grid the run carved on, from its report.json.
VoxelGrid RunGrid(const fs::path& run_dir) {
  const fs::path path = run_dir / "report.json";
  const nlohmann::json report = ReadJsonFile(path, "the run's report; give a folder that `panicle3d run` wrote");
  try {
    const nlohmann::json& o = report.at("options");
    VoxelGrid grid;
    const auto origin = o.at("grid_origin").get<std::vector<double>>();
    const auto dims = o.at("grid_dims").get<std::vector<int>>();
    if (origin.size() != 3 || dims.size() != 3) throw std::out_of_range("grid_origin/grid_dims");
    grid.origin_mm = {origin[0], origin[1], origin[2]};
    grid.dims = {dims[0], dims[1], dims[2]};
    grid.voxel_mm = o.at("voxel_mm").get<double>();
    grid.Check(path.string());
    return grid;
  } catch (const nlohmann::json::exception&) {
  } catch (const std::out_of_range&) {
  }
  ThrowInputError("{}: has no options grid_origin, grid_dims and voxel_mm; give a folder that `panicle3d run` wrote",
                  path.string());
}

struct TruePanicle {
  std::uint32_t id = 0;
  Eigen::Vector3d base, tip;
  double length_mm = 0;
  int primary_branches = 0;
};

std::vector<TruePanicle> ReadTruePanicles(const fs::path& truth_dir) {
  const fs::path path = truth_dir / "panicles.json";
  const nlohmann::json j = ReadJsonFile(
      path, "the per-panicle truth; simulate the plant again with this panicle3d (`panicle3d simulate` writes it)");
  std::vector<TruePanicle> panicles;
  try {
    for (const nlohmann::json& r : j.at("panicles")) {
      TruePanicle t;
      t.id = r.at("panicle").get<std::uint32_t>();
      const auto base = r.at("base_mm").get<std::vector<double>>(), tip = r.at("tip_mm").get<std::vector<double>>();
      if (base.size() != 3 || tip.size() != 3) throw std::out_of_range("base_mm/tip_mm");
      t.base = {base[0], base[1], base[2]};
      t.tip = {tip[0], tip[1], tip[2]};
      t.length_mm = r.at("length_mm").get<double>();
      t.primary_branches = r.at("primary_branches").get<int>();
      panicles.push_back(t);
    }
  } catch (const std::exception&) {
    ThrowInputError("{}: each panicle needs panicle, base_mm, tip_mm, length_mm and primary_branches; see "
                    "docs/formats.md#simulate",
                    path.string());
  }
  return panicles;
}

// Per SRM voxel, its predicted panicle (0: not PM), from PM.ply's `panicle`.
std::vector<std::uint32_t> PredictedIds(const fs::path& run_dir, const VoxelGrid& grid,
                                        const std::vector<std::uint64_t>& srm, std::size_t panicles) {
  const fs::path path = run_dir / "PM.ply";
  const PointCloud pm = ReadPly(path);
  const PlyScalarField* panicle = pm.FindScalar("panicle");
  if (!panicle) {
    ThrowInputError("{}: has no 'panicle' property (made before panicle instances); run the plant again",
                    path.string());
  }
  const std::vector<std::uint64_t> indices = CloudVoxelIndices(pm, grid, path);
  std::vector<std::uint32_t> ids(srm.size(), 0);
  for (std::size_t i = 0; i < indices.size(); ++i) {
    const auto at = std::lower_bound(srm.begin(), srm.end(), indices[i]);
    if (at == srm.end() || *at != indices[i]) {
      ThrowInputError("{}: has points that are not in the SRM.ply beside it; PM must be part of its SRM",
                      path.string());
    }
    const double id = panicle->values[i];
    if (!(id >= 1 && id <= double(panicles)) || id != std::floor(id)) {
      ThrowInputError("{}: point {} has panicle {}; PM voxels carry the ids 1 .. {} of the panicles.csv beside it",
                      path.string(), i, id, panicles);
    }
    ids[std::size_t(at - srm.begin())] = std::uint32_t(id);
  }
  return ids;
}

// Pairs cheapest first while the cost is at most `match_mm` (traits_metrics.h).
std::vector<PanicleMatch> MatchPanicles(const std::vector<traits::PanicleTraits>& predicted,
                                        const std::vector<TruePanicle>& truth, double match_mm) {
  // (cost, predicted id, truth id, truth position): ties go to the lower ids.
  std::vector<std::tuple<double, std::uint32_t, std::uint32_t, std::size_t>> pairs;
  for (std::size_t p = 0; p < predicted.size(); ++p) {
    for (std::size_t t = 0; t < truth.size(); ++t) {
      const double cost = (predicted[p].base_mm - truth[t].base).norm() + (predicted[p].tip_mm - truth[t].tip).norm();
      if (cost <= match_mm) pairs.emplace_back(cost, predicted[p].panicle, truth[t].id, t);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> used_p(predicted.size()), used_t(truth.size());
  std::vector<PanicleMatch> matches;
  for (const auto& [cost, id, truth_id, t] : pairs) {
    const std::size_t p = id - 1;  // rows are numbered 1, 2, ... (checked when read)
    if (used_p[p] || used_t[t]) continue;
    used_p[p] = used_t[t] = true;
    matches.push_back({predicted[p].panicle, truth[t].id, (predicted[p].base_mm - truth[t].base).norm(),
                       (predicted[p].tip_mm - truth[t].tip).norm(), 0.0});
  }
  return matches;
}

}  // namespace

TraitAgreement Agreement(const std::string& trait, const std::vector<double>& predicted,
                         const std::vector<double>& truth) {
  TraitAgreement a;
  a.trait = trait;
  a.n = truth.size();
  if (predicted.size() != truth.size() || truth.empty()) {
    ThrowInternalError("Agreement({}): {} predictions for {} truths", trait, predicted.size(), truth.size());
  }
  double mean = 0, absolute = 0, squares = 0, spread = 0;
  for (const double t : truth) mean += t;
  mean /= double(a.n);
  for (std::size_t i = 0; i < a.n; ++i) {
    absolute += std::abs(predicted[i] - truth[i]);
    squares += (predicted[i] - truth[i]) * (predicted[i] - truth[i]);
    spread += (truth[i] - mean) * (truth[i] - mean);
  }
  a.mae = absolute / double(a.n);
  a.rrmse = mean != 0 ? std::sqrt(squares / double(a.n)) / std::abs(mean) : 0.0;
  a.r2 = spread > 0 ? 1.0 - squares / spread : 0.0;
  return a;
}

void EvaluateTraitsOptions::Declare(OptionSet& set) {
  set.Path("pred", &pred_dir, PathRole::kInputFolder, "a run's output folder (panicles.csv, PM.ply, SRM.ply)");
  set.Path("truth", &truth_dir, PathRole::kInputFolder,
           "a simulated plant's truth/ folder (panicles.json, voxels.ply with int panicle)");
  set.Path("json", &json_path, PathRole::kOutput, "also write the result as JSON").NoEffectOnOutput();
  set.Number("match_mm", &match_mm,
             "a predicted and a true panicle match when their neck distance plus tip distance is at most this, mm")
      .Min(0, true);
}

void EvaluateTraitsOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (pred_dir.empty()) ThrowOptionError("pred", "give the run's output folder");
  if (truth_dir.empty()) ThrowOptionError("truth", "give the simulated plant's truth/ folder");
}

namespace {

// Per SRM voxel, the predicted and the true panicle ids, and the sizes and overlaps of
// the instances they make.
struct InstanceVoxels {
  std::map<std::uint32_t, std::uint64_t> predicted_size, truth_size;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint64_t> overlap;
};

InstanceVoxels ReadInstanceVoxels(const EvaluateTraitsOptions& options, const VoxelGrid& grid, std::size_t panicles) {
  const fs::path srm_path = options.pred_dir / "SRM.ply";
  std::vector<std::uint64_t> srm = CloudVoxelIndices(ReadPly(srm_path), grid, srm_path);
  std::sort(srm.begin(), srm.end());
  srm.erase(std::unique(srm.begin(), srm.end()), srm.end());
  const std::vector<std::uint32_t> predicted = PredictedIds(options.pred_dir, grid, srm, panicles);
  const fs::path truth_ply = options.truth_dir / "voxels.ply";
  const TruthVoxels truth_voxels = ReadTruthVoxels(truth_ply, grid);
  if (truth_voxels.panicle.empty()) {
    ThrowInputError("{}: has no 'panicle' property (an older simulator's truth); simulate the plant again",
                    truth_ply.string());
  }
  const std::vector<std::uint16_t> truth = TransferTruthPanicles(grid, srm, truth_voxels);
  InstanceVoxels v;
  for (std::size_t i = 0; i < srm.size(); ++i) {
    if (predicted[i]) ++v.predicted_size[predicted[i]];
    if (truth[i]) ++v.truth_size[truth[i]];
    if (predicted[i] && truth[i]) ++v.overlap[{predicted[i], truth[i]}];
  }
  return v;
}

// Each match's IoU, and the traits of both sides.
void CompareMatches(const std::vector<traits::PanicleTraits>& predicted, const std::vector<TruePanicle>& truth,
                    InstanceVoxels* voxels, double voxel_mm3, TraitsEvaluation* e) {
  std::map<std::string, TraitPairs> pairs;
  for (PanicleMatch& m : e->matches) {
    const std::uint64_t both = voxels->overlap[{m.predicted, m.truth}];
    const std::uint64_t either = voxels->predicted_size[m.predicted] + voxels->truth_size[m.truth] - both;
    m.iou = either > 0 ? double(both) / double(either) : 0.0;
    e->mean_iou += m.iou / double(e->matches.size());
    const traits::PanicleTraits& p = predicted[m.predicted - 1];
    const TruePanicle& t =
        *std::find_if(truth.begin(), truth.end(), [&](const TruePanicle& r) { return r.id == m.truth; });
    auto add = [&](const std::string& trait, double pv, double tv) {
      pairs[trait].predicted.push_back(pv);
      pairs[trait].truth.push_back(tv);
    };
    add("length_mm", p.length_mm, t.length_mm);
    add("volume_mm3", p.volume_mm3, double(voxels->truth_size[m.truth]) * voxel_mm3);
    add("primary_branches", p.primary_branches, t.primary_branches);
    add("droop_deg", p.droop_deg, traits::DroopDeg(t.base, t.tip));
  }
  for (const char* trait : {"length_mm", "volume_mm3", "primary_branches", "droop_deg"}) {
    if (!pairs.count(trait)) continue;
    pairs[trait].trait = trait;
    e->traits.push_back(Agreement(trait, pairs[trait].predicted, pairs[trait].truth));
    e->pairs.push_back(pairs[trait]);
  }
}

void ListUnmatched(const std::vector<traits::PanicleTraits>& predicted, const std::vector<TruePanicle>& truth,
                   TraitsEvaluation* e) {
  std::set<std::uint32_t> matched_p, matched_t;
  for (const PanicleMatch& m : e->matches) matched_p.insert(m.predicted), matched_t.insert(m.truth);
  for (const traits::PanicleTraits& p : predicted) {
    if (!matched_p.count(p.panicle)) e->unmatched_predicted.push_back(p.panicle);
  }
  for (const TruePanicle& t : truth) {
    if (!matched_t.count(t.id)) e->unmatched_truth.push_back(t.id);
  }
}

}  // namespace

TraitsEvaluation EvaluateTraits(const EvaluateTraitsOptions& options) {
  options.Check();
  if (!options.json_path.empty()) CheckWritableFile(options.json_path);
  const VoxelGrid grid = RunGrid(options.pred_dir);
  const std::vector<traits::PanicleTraits> predicted = traits::ReadPanicleTable(options.pred_dir / "panicles.csv");
  for (std::size_t k = 0; k < predicted.size(); ++k) {
    if (predicted[k].panicle != k + 1) {
      ThrowInputError("{}: row {} is panicle {}; the rows number the panicles 1, 2, ... in order",
                      (options.pred_dir / "panicles.csv").string(), k + 1, predicted[k].panicle);
    }
  }
  const std::vector<TruePanicle> truth = ReadTruePanicles(options.truth_dir);
  InstanceVoxels voxels = ReadInstanceVoxels(options, grid, predicted.size());
  TraitsEvaluation e;
  e.predicted = predicted.size();
  e.truth = truth.size();
  e.count_error = long(e.predicted) - long(e.truth);
  e.matches = MatchPanicles(predicted, truth, options.match_mm);
  CompareMatches(predicted, truth, &voxels, std::pow(grid.voxel_mm, 3), &e);
  ListUnmatched(predicted, truth, &e);
  if (!options.json_path.empty()) WriteBytesAtomically(options.json_path, JsonText(ToJson(e)));
  return e;
}

nlohmann::json ToJson(const TraitsEvaluation& e) {
  nlohmann::json traits = nlohmann::json::array(), matches = nlohmann::json::array();
  for (const TraitAgreement& a : e.traits) {
    traits.push_back({{"trait", a.trait}, {"n", a.n}, {"mae", a.mae}, {"rrmse", a.rrmse}, {"r2", a.r2}});
  }
  for (const PanicleMatch& m : e.matches) {
    matches.push_back(
        {{"predicted", m.predicted}, {"truth", m.truth}, {"neck_mm", m.neck_mm}, {"tip_mm", m.tip_mm}, {"iou", m.iou}});
  }
  return {{"predicted", e.predicted},
          {"truth", e.truth},
          {"count_error", e.count_error},
          {"mean_iou", e.mean_iou},
          {"traits", traits},
          {"matches", matches},
          {"unmatched_predicted", e.unmatched_predicted},
          {"unmatched_truth", e.unmatched_truth}};
}

}  // namespace panicle3d::evaluation
