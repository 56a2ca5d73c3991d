// The paper's Table 1: 3D segmentation time and IoU against the number of panicle-
// segmented views used for voting, over several simulated plants of both stages.
// SFS and SSRM use all views once per plant; each row re-votes from the stored first
// hits and re-runs VCCS + classification, which is what the paper times. Rows for both
// coarse rules: the default majority of pooled votes and the paper's mask-point rule.
//   build/release/bench/bench_table1 [--plants 6] [--views 90] [--width 1500] [--height 1000]
//       [--voxel-mm 1] [--model models/segnet-lite.pt] [--panicle-threshold 0.5] [--majority-margin 0]
//       [--work /tmp/panicle3d-table1]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/carving/reduced_camera.h"
#include "panicle3d/core/checksum.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/core/process_memory.h"
#include "panicle3d/core/staging_directory.h"
#include "panicle3d/evaluation/metrics3d.h"
#include "panicle3d/pipeline/reconstruct.h"
#include "panicle3d/pipeline/run.h"
#include "panicle3d/segmentation2d/segment.h"
#include "panicle3d/segmentation3d/classify.h"
#include "panicle3d/segmentation3d/panicle_segmentation.h"
#include "panicle3d/segmentation3d/voting.h"
#include "panicle3d/simulation/simulator.h"

namespace fs = std::filesystem;
using namespace panicle3d;

namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Stat {
  std::vector<double> values;
  double Mean() const {
    double s = 0;
    for (double v : values) s += v;
    return values.empty() ? 0 : s / values.size();
  }
  double Sd() const {
    if (values.size() < 2) return 0;
    const double m = Mean();
    double s = 0;
    for (double v : values) s += (v - m) * (v - m);
    return std::sqrt(s / (values.size() - 1));
  }
};

}  // namespace

int main(int argc, char** argv) {
  panicle3d::KeepFreedMemoryForReuse();
  CLI::App app{"Table 1 of the paper on simulated plants"};
  int plants = 6, views = 90, width = 1500, height = 1000;
  double voxel_mm = 1.0, seed_mm = segmentation3d::SupervoxelOptions{}.seed_resolution_mm;
  double panicle_threshold = pipeline::RunOptions{}.panicle_threshold;
  double majority_margin = segmentation3d::ClassifyOptions{}.majority_margin;
  fs::path model, work = "/tmp/panicle3d-table1";
  app.add_option("--plants", plants, "simulated plants, alternating flowering/mature");
  app.add_option("--views", views);
  app.add_option("--width", width);
  app.add_option("--height", height);
  app.add_option("--voxel-mm", voxel_mm);
  app.add_option("--seed-mm", seed_mm, "VCCS seed spacing");
  app.add_option("--model", model, "SegNet model: adds the model rows");
  app.add_option("--panicle-threshold", panicle_threshold, "with --model: SegmentOptions::panicle_threshold");
  app.add_option("--majority-margin", majority_margin, "ClassifyOptions::majority_margin (majority rows)");
  app.add_option("--work", work, "cache of simulated plants and masks");
  CLI11_PARSE(app, argc, argv);
  {
    segmentation3d::ClassifyOptions check;
    check.majority_margin = majority_margin;
    check.Check();  // before hours of rendering, not after the first plant
  }

  const std::vector<int> counts{3, 5, 6, 9, 10, 15, 30, 45, 90};
  VoxelGrid grid;
  grid.voxel_mm = voxel_mm;
  grid.dims = (Eigen::Vector3d(1024, 1024, 1000) / voxel_mm).cast<int>();
  std::vector<std::string> sources{"truth masks"};
  if (!model.empty()) sources.push_back("model");
  const std::vector<std::pair<std::string, segmentation3d::CoarseRule>> rules{
      {"", segmentation3d::CoarseRule::kMajority}, {", paper rule", segmentation3d::CoarseRule::kMaskPoint}};
  std::vector<std::string> row_names;
  for (const std::string& source : sources)
    for (const auto& rule : rules) row_names.push_back(source + rule.first);
  std::map<std::string, std::map<int, Stat>> time, iou;

  for (int p = 0; p < plants; ++p) {
    simulation::SimulateOptions sim;
    sim.seed = 500 + p;
    sim.stage = p % 2 ? simulation::GrowthStage::kMature : simulation::GrowthStage::kFlowering;
    sim.views = views;
    sim.rig.width = width;
    sim.rig.height = height;
    sim.out_dir = work / fmt::format("plant-{}-{}x{}-{}", sim.seed, width, height, views);
    if (!fs::exists(sim.out_dir / "simulation.json")) simulation::Simulate(sim);
    const fs::path root = sim.out_dir;

    // Stored first hits of every view (what voting reuses).
    std::vector<std::vector<surface::FirstHit>> hits(static_cast<std::size_t>(views));
    std::mutex mutex;
    pipeline::ReconstructOptions rec;
    rec.images_dir = root / "images";
    rec.rig_path = root / "truth" / "rig.yml";
    rec.views.timestamps = root / "timestamps.txt";
    rec.sfs.grid = grid;
    const pipeline::ReconstructResult model3d =
        pipeline::Reconstruct(rec, {}, [&](int view, const std::vector<surface::FirstHit>& h) {
          std::lock_guard<std::mutex> lock(mutex);
          hits[std::size_t(view)] = h;
        });
    const Camera reduced = carving::ReduceCamera(model3d.rig.camera, model3d.decode_reduction);

    const PointCloud truth_cloud = ReadPly(root / "truth" / "voxels.ply");
    std::vector<std::uint64_t> truth_indices;
    std::vector<std::uint8_t> truth_labels;
    {
      std::map<std::uint64_t, std::uint8_t> merged;
      const auto* label = truth_cloud.FindScalar("label");
      for (std::size_t i = 0; i < truth_cloud.points.size(); ++i) {
        const Eigen::Vector3i v = grid.VoxelOf(truth_cloud.points[i].cast<double>());
        if (grid.Contains(v)) merged[grid.Index(v.x(), v.y(), v.z())] |= std::uint8_t(label->values[i] != 0);
      }
      for (const auto& [index, l] : merged) {
        truth_indices.push_back(index);
        truth_labels.push_back(l);
      }
    }
    const std::vector<std::uint8_t> truth =
        evaluation::TransferTruthLabels(grid, model3d.srm.indices, truth_indices, truth_labels);

    for (const std::string& source : sources) {
      fs::path masks_dir = root / "masks" / "panicle";
      if (source == "model") {
        // Cached per model file and threshold, so a retrained model never meets old masks.
        masks_dir = root / "masks" / fmt::format("segnet-{}-t{}", Sha256OfFile(model).substr(0, 16), panicle_threshold);
        if (!fs::exists(masks_dir)) {
          // Staged and renamed when complete: an interrupted run must not leave a cache
          // that looks whole to the next one.
          StagingDirectory staging(masks_dir, false);
          segmentation2d::SegmentOptions s;
          s.model_path = model;
          s.images_dir = root / "images";
          s.out_dir = staging.path();
          s.silhouettes_dir = root / "masks" / "silhouette";
          s.panicle_threshold = panicle_threshold;
          segmentation2d::Segment(s);
          staging.Commit();
        }
      }
      std::vector<cv::Mat> masks(static_cast<std::size_t>(views));
      for (int v = 0; v < views; ++v) {
        const cv::Mat full = ReadMask(masks_dir / (simulation::ViewStem(v, views) + ".png"));
        cv::Mat small;
        cv::resize(full, small, cv::Size(reduced.width, reduced.height), 0, 0, cv::INTER_AREA);
        masks[std::size_t(v)] = small >= 128;
      }
      for (int n : counts) {
        if (n > views) continue;
        for (const auto& [rule_name, rule] : rules) {
          const std::string row = source + rule_name;
          const auto t0 = std::chrono::steady_clock::now();
          segmentation3d::VoteAccumulator votes;
          for (std::size_t v : pipeline::EvenlySpacedViews(std::size_t(views), std::size_t(n))) {
            votes.AddView(hits[v], masks[v]);
          }
          segmentation3d::PanicleSegmentationOptions options;
          options.supervoxels.seed_resolution_mm = seed_mm;
          options.classify.coarse_rule = rule;
          options.classify.majority_margin = majority_margin;
          const auto seg =
              segmentation3d::SegmentPanicles(model3d.srm, model3d.ssrm, votes.Tally(model3d.srm.indices), options);
          time[row][n].values.push_back(Seconds(t0));
          iou[row][n].values.push_back(evaluation::ComparePanicleLabels(seg.srm_is_panicle, truth).iou);
          std::fprintf(stderr, "plant %d (%s) %s n=%d IoU %.3f\n", p, simulation::ToString(sim.stage).c_str(),
                       row.c_str(), n, iou[row][n].values.back());
        }
      }
    }
  }

  fmt::print("Table 1 on {} simulated plants ({} views of {}x{}, {} mm voxels, seed {} mm)\n", plants, views, width,
             height, voxel_mm, seed_mm);
  fmt::print("{:<40}", "panicle-segmented images");
  for (int n : counts) fmt::print("{:>7}", n);
  fmt::print("\n{:<40}", "paper: mean time (min)");
  for (double t : {0.83, 0.94, 1.04, 1.15, 1.16, 1.40, 2.14, 2.82, 5.10}) fmt::print("{:>7.2f}", t);
  fmt::print("\n{:<40}", "paper: mean IoU");
  for (double t : {0.86, 0.88, 0.89, 0.91, 0.92, 0.93, 0.94, 0.94, 0.95}) fmt::print("{:>7.2f}", t);
  fmt::print("\n");
  for (const std::string& source : row_names) {
    auto row = [&](const std::string& name, std::map<int, Stat>& stats, bool sd, double scale) {
      fmt::print("{:<40}", source + ": " + name);
      for (int n : counts) {
        if (!stats.count(n)) {
          fmt::print("{:>7}", "-");
          continue;
        }
        fmt::print("{:>7.3f}", (sd ? stats[n].Sd() : stats[n].Mean()) * scale);
      }
      fmt::print("\n");
    };
    row("mean time (s)", time[source], false, 1.0);
    row("SD time (s)", time[source], true, 1.0);
    row("mean IoU", iou[source], false, 1.0);
    row("SD IoU", iou[source], true, 1.0);
  }
  return 0;
}
