// Per-panicle traits against the simulator's truth over held-out plants (flowering and
// mature alternately, 10-40 tillers as the simulator draws them), each run as a new user
// types it - `panicle3d run` with its defaults - once with the truth 2D masks and once
// with the shipped model; then `evaluate traits` pooled over the plants.
//   build/release/bench/bench_traits [--plants 12] [--first-seed 1700] [--views 90] [--width 1500]
//       [--height 1000] [--model models/segnet-lite.pt] [--cli build/release/panicle3d]
//       [--paper-scale-plant DIR] [--work /tmp/panicle3d-traits]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "panicle3d/evaluation/traits_metrics.h"
#include "panicle3d/simulation/simulator.h"

namespace fs = std::filesystem;
using namespace panicle3d;

namespace {

struct Source {
  std::string name;
  std::vector<std::string> flags;  // how `run` gets its 2D masks
};

// Pooled over plants: per-plant count errors, matched pairs, IoUs, trait stage figures.
struct Pool {
  std::vector<long> count_errors;
  std::map<std::string, evaluation::TraitPairs> pairs;
  std::vector<double> ious, trait_seconds;
  double peak_rss_gb = 0;
  std::size_t matched = 0, truth = 0;
};

void RunPlant(const fs::path& plant, const Source& source, const fs::path& out, const std::string& cli, Pool* pool) {
  std::string command = fmt::format("{} -q run --images {} --rig {} --timestamps {} --out {} --overwrite", cli,
                                    (plant / "images").string(), (plant / "truth" / "rig.yml").string(),
                                    (plant / "timestamps.txt").string(), out.string());
  for (const std::string& f : source.flags) command += " " + f;
  if (std::system(command.c_str()) != 0) throw std::runtime_error("failed: " + command);
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(out / "report.json"));
  for (const auto& s : report.at("stages")) {
    if (s.at("name") == "traits") pool->trait_seconds.push_back(s.at("seconds").get<double>());
  }
  pool->peak_rss_gb = std::max(pool->peak_rss_gb, report.at("peak_rss_bytes").get<double>() / 1e9);
  evaluation::EvaluateTraitsOptions o;
  o.pred_dir = out;
  o.truth_dir = plant / "truth";
  const evaluation::TraitsEvaluation e = evaluation::EvaluateTraits(o);
  pool->count_errors.push_back(e.count_error);
  pool->truth += e.truth;
  pool->matched += e.matches.size();
  for (const auto& m : e.matches) pool->ious.push_back(m.iou);
  for (const evaluation::TraitPairs& p : e.pairs) {
    evaluation::TraitPairs& into = pool->pairs[p.trait];
    into.trait = p.trait;
    into.predicted.insert(into.predicted.end(), p.predicted.begin(), p.predicted.end());
    into.truth.insert(into.truth.end(), p.truth.begin(), p.truth.end());
  }
  std::fprintf(stderr, "%s %s: %zu predicted, %zu true, %zu matched\n", plant.filename().c_str(), source.name.c_str(),
               e.predicted, e.truth, e.matches.size());
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / double(v.size());
}

void PrintPool(const std::string& name, const Pool& p) {
  double count_mae = 0, exact = 0;
  for (long e : p.count_errors) count_mae += std::abs(double(e)), exact += e == 0;
  const std::size_t plants = p.count_errors.size();
  fmt::print("\n{} ({} plants, {} true panicles, {} matched)\n", name, plants, p.truth, p.matched);
  fmt::print("| measure | value | target |\n| --- | --- | --- |\n");
  fmt::print("| panicle count MAE per plant | {:.2f} | <= 1 |\n", count_mae / double(plants));
  fmt::print("| plants with the exact count | {:.0f} % | >= 50 % |\n", 100 * exact / double(plants));
  auto agreement = [&](const char* trait) {
    const auto it = p.pairs.find(trait);
    return it == p.pairs.end() ? evaluation::TraitAgreement{}
                               : evaluation::Agreement(trait, it->second.predicted, it->second.truth);
  };
  fmt::print("| length rRMSE (MAE) | {:.1f} % ({:.1f} mm) | <= 3 % |\n", 100 * agreement("length_mm").rrmse,
             agreement("length_mm").mae);
  fmt::print("| volume R2 against truth-labelled SRM volume | {:.3f} | >= 0.95 |\n", agreement("volume_mm3").r2);
  fmt::print("| primary branches MAE | {:.2f} | <= 2 |\n", agreement("primary_branches").mae);
  fmt::print("| droop MAE | {:.1f} deg | - |\n", agreement("droop_deg").mae);
  fmt::print("| mean matched instance IoU | {:.3f} | >= 0.80 |\n", Mean(p.ious));
  double slowest = 0;
  for (double s : p.trait_seconds) slowest = std::max(slowest, s);
  fmt::print("| trait stage (mean, max) | {:.2f} s, {:.2f} s | <= 5 s at paper scale |\n", Mean(p.trait_seconds),
             slowest);
  fmt::print("| run peak RSS (max) | {:.2f} GB | <= 4 GB |\n", p.peak_rss_gb);
}

}  // namespace

int main(int argc, char** argv) {
  int plants = 12, views = 90, width = 1500, height = 1000;
  std::uint64_t first_seed = 1700;
  std::string model = "models/segnet-lite.pt", cli = "build/release/panicle3d", paper_plant;
  fs::path work = "/tmp/panicle3d-traits";
  CLI::App app("per-panicle traits against the simulator's truth");
  app.add_option("--plants", plants, "held-out plants");
  app.add_option("--first-seed", first_seed, "seed of the first plant (the shipped model saw seeds below 1000)");
  app.add_option("--views", views);
  app.add_option("--width", width);
  app.add_option("--height", height);
  app.add_option("--model", model, "the model for the second run of each plant (empty: truth masks only)");
  app.add_option("--cli", cli, "the panicle3d executable");
  app.add_option("--paper-scale-plant", paper_plant, "also a simulated paper-scale plant folder (scripts/demo.sh)");
  app.add_option("--work", work);
  CLI11_PARSE(app, argc, argv);

  std::vector<fs::path> folders;
  for (int p = 0; p < plants; ++p) {
    simulation::SimulateOptions sim;
    sim.seed = first_seed + std::uint64_t(p);
    sim.stage = p % 2 ? simulation::GrowthStage::kMature : simulation::GrowthStage::kFlowering;
    sim.views = views;
    sim.rig.width = width;
    sim.rig.height = height;
    sim.out_dir = work / fmt::format("plant-{}-{}x{}-{}", sim.seed, width, height, views);
    if (!fs::exists(sim.out_dir / "simulation.json")) simulation::Simulate(sim);
    folders.push_back(sim.out_dir);
  }
  if (!paper_plant.empty()) folders.push_back(paper_plant);
  std::vector<Source> sources{{"truth 2D masks", {"--panicle-masks"}}};
  if (!model.empty()) sources.push_back({"shipped model " + model, {"--model", model}});
  for (const Source& source : sources) {
    Pool pool;
    for (const fs::path& plant : folders) {
      Source s = source;
      if (s.flags.size() == 1) s.flags.push_back((plant / "masks" / "panicle").string());
      RunPlant(plant, s, work / "runs" / (plant.filename().string() + (s.flags[0] == "--model" ? "-model" : "-truth")),
               cli, &pool);
    }
    PrintPool(source.name, pool);
  }
  return 0;
}
