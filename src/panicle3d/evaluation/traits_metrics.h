#pragma once
// `panicle3d evaluate traits`: per-panicle traits of a run (OUT/panicles.csv, PM.ply with
// int panicle) against the simulator's truth (truth/panicles.json, truth/voxels.ply with
// int panicle).
//
// Matching: every (predicted, true) pair costs the distance between their necks plus the
// distance between their tips; pairs are taken cheapest first (ties: lower ids), each
// panicle at most once, while the cost is at most `match_mm`.
// Truth volume: the SRM voxels whose nearest truth voxel is that panicle's (the visual
// hull's excess belongs to the panicle it surrounds), so it is comparable with the
// predicted voxel count. Instance IoU: over SRM voxels, a predicted panicle's voxels
// against its match's truth-labelled SRM voxels.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::evaluation {

struct EvaluateTraitsOptions {
  std::filesystem::path pred_dir;   // a run's output folder
  std::filesystem::path truth_dir;  // a simulated plant's truth/ folder
  std::filesystem::path json_path;  // also write the result here (empty: not)
  double match_mm = 100.0;

  void Declare(OptionSet& set);
  void Check() const;
};

// Agreement of one trait over the matched panicles.
struct TraitAgreement {
  std::string trait;
  std::size_t n = 0;
  double mae = 0, rrmse = 0, r2 = 0;  // rRMSE: RMSE / mean truth; R^2 against the truth's mean
};

// One trait's values over the matched panicles, predicted and true, in match order.
struct TraitPairs {
  std::string trait;
  std::vector<double> predicted, truth;
};

struct PanicleMatch {
  std::uint32_t predicted = 0, truth = 0;
  double neck_mm = 0, tip_mm = 0, iou = 0;
};

struct TraitsEvaluation {
  std::size_t predicted = 0, truth = 0;
  long count_error = 0;  // predicted - truth
  std::vector<PanicleMatch> matches;
  std::vector<std::uint32_t> unmatched_predicted, unmatched_truth;
  std::vector<TraitAgreement> traits;  // length_mm, volume_mm3, primary_branches, droop_deg
  std::vector<TraitPairs> pairs;       // the values they come from, in the same order
  double mean_iou = 0;                 // over the matches (0 without any)
};

// Throws InputError naming the file for a missing or malformed input, a truth from a
// simulator without panicle ids, or a run without instances.
TraitsEvaluation EvaluateTraits(const EvaluateTraitsOptions& options);

nlohmann::json ToJson(const TraitsEvaluation& evaluation);

// Agreement of `predicted` with `truth` (same length, at least one pair).
TraitAgreement Agreement(const std::string& trait, const std::vector<double>& predicted,
                         const std::vector<double>& truth);

}  // namespace panicle3d::evaluation
