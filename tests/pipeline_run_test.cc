// `panicle3d run` end to end on a small simulated plant, with the simulator's truth
// panicle masks standing in for SegNet.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/evaluation/metrics3d.h"
#include "panicle3d/evaluation/traits_metrics.h"
#include "panicle3d/pipeline/run.h"
#include "panicle3d/segmentation2d/architecture.h"
#include "panicle3d/segmentation2d/segnet_model.h"
#include "panicle3d/traits/panicle_table.h"
#include "simulation_cache.h"
#include "test_support.h"

namespace panicle3d::pipeline {
namespace {

namespace fs = std::filesystem;

// 2 mm voxels keep SFS and VCCS small enough for the sanitizer build.
VoxelGrid TestGrid() {
  VoxelGrid grid;
  grid.dims = {512, 512, 500};
  grid.voxel_mm = 2.0;
  return grid;
}

fs::path Plant() {
  simulation::SimulateOptions o;
  o.views = 18;
  o.rig.width = 1200;
  o.rig.height = 800;
  o.seed = 11;
  o.plant.min_tillers = 12;
  o.plant.max_tillers = 12;
  return testing::CachedSimulation(o, "run");
}

RunOptions TruthMaskRun(const fs::path& plant, const fs::path& out) {
  RunOptions o;
  o.reconstruct.images_dir = plant / "images";
  o.reconstruct.rig_path = plant / "truth" / "rig.yml";
  o.reconstruct.views.timestamps = plant / "timestamps.txt";
  o.reconstruct.sfs.grid = TestGrid();
  o.panicle_masks_dir = plant / "masks" / "panicle";
  o.segmentation.supervoxels.seed_resolution_mm = 8.0;
  o.out_dir = out;
  return o;
}

// A run whose voting masks come from an untrained net (scratch/model.pt, trained for
// `training_size` views) at a low threshold, which marks plenty of pixels.
RunOptions UntrainedModelRun(const fs::path& plant, const testing::ScratchDir& scratch, cv::Size training_size,
                             const fs::path& out) {
  segmentation2d::SegNetModel model = segmentation2d::SegNetModel::Create(segmentation2d::Architecture::kSegNetLite, 5);
  model.set_training_image_size(training_size);
  model.Save(scratch / "model.pt");
  RunOptions o = TruthMaskRun(plant, out);
  o.panicle_masks_dir.clear();
  o.model_path = scratch / "model.pt";
  o.panicle_threshold = 0.3;
  return o;
}

// PM.ply and SPM.ply name each voxel's panicle, panicles.csv has a row per panicle, and
// the instances match the simulator's panicles.
void ExpectPanicleInstances(const fs::path& plant, const fs::path& out, const RunResult& r,
                            const nlohmann::json& report) {
  const PointCloud pm = ReadPly(out / "PM.ply"), spm = ReadPly(out / "SPM.ply");
  ASSERT_TRUE(pm.FindScalar("panicle") && spm.FindScalar("panicle"));
  const auto& ids = pm.FindScalar("panicle")->values;
  EXPECT_GE(*std::min_element(ids.begin(), ids.end()), 1.0) << "every PM voxel belongs to a panicle";
  EXPECT_EQ(*std::max_element(ids.begin(), ids.end()), double(r.panicles.size()));
  EXPECT_EQ(traits::ReadPanicleTable(out / "panicles.csv").size(), r.panicles.size());
  EXPECT_EQ(report["traits"]["panicle_count"].get<std::size_t>(), r.panicles.size());
  evaluation::EvaluateTraitsOptions o;
  o.pred_dir = out;
  o.truth_dir = plant / "truth";
  const evaluation::TraitsEvaluation e = evaluation::EvaluateTraits(o);
  ASSERT_FALSE(e.traits.empty());
  EXPECT_EQ(e.traits[0].trait, "length_mm");
  std::printf("panicles %zu predicted, %zu true, %zu matched, mean IoU %.3f, length rRMSE %.3f\n", e.predicted, e.truth,
              e.matches.size(), e.mean_iou, e.traits[0].rrmse);
  // On this small plant (2 mm voxels, 18 views) measured: 9 predicted, 12 true, 5 matched,
  // mean IoU 0.614, length rRMSE 0.244; bench_traits measures the method at full scale.
  EXPECT_LE(std::abs(e.count_error), 4);
  EXPECT_GE(e.matches.size(), 4u);
  EXPECT_GE(e.mean_iou, 0.5);
  EXPECT_LE(e.traits[0].rrmse, 0.35);
}

TEST(Run, SegmentsTheSimulatedPanicles) {
  const fs::path plant = Plant();
  testing::ScratchDir scratch;
  const RunResult r = RunPipeline(TruthMaskRun(plant, scratch / "out"));
  for (const char* file :
       {"SRM.ply", "SSRM.ply", "PM.ply", "SPM.ply", "report.json", "masks/silhouette/view_000.png"}) {
    EXPECT_TRUE(fs::exists(scratch / "out" / file)) << file;
  }
  EXPECT_EQ(r.views, 18u);
  EXPECT_EQ(r.voting_views, 18u);
  EXPECT_GT(r.pm, 0u);
  EXPECT_LT(r.pm, r.srm);
  EXPECT_LE(r.spm, r.pm);
  EXPECT_LE(r.spm, r.ssrm);
  const PointCloud spm = ReadPly(scratch / "out" / "SPM.ply");
  EXPECT_EQ(spm.colors.size(), spm.points.size()) << "SPM carries the SSRM colours";
  const evaluation::Metrics3d m = evaluation::EvaluatePanicleFiles(
      scratch / "out" / "SRM.ply", scratch / "out" / "PM.ply", plant / "truth" / "voxels.ply", TestGrid());
  EXPECT_GE(m.iou, 0.9) << "tp " << m.tp << " fp " << m.fp << " fn " << m.fn;  // measured 0.933
  const auto report = nlohmann::json::parse(std::ifstream(scratch / "out" / "report.json"));
  EXPECT_EQ(report["counts"]["PM"].get<std::size_t>(), r.pm);
  const PointCloud srm = ReadPly(scratch / "out" / "SRM.ply");
  const auto* score = srm.FindScalar("score");
  const auto* votes = srm.FindScalar("votes");
  ASSERT_TRUE(score && votes) << "SRM.ply carries each voxel's score and vote count";
  for (std::size_t i = 0; i < srm.points.size(); ++i) {
    ASSERT_LE(std::abs(score->values[i]), votes->values[i]);
    ASSERT_EQ(std::fmod(votes->values[i] - score->values[i], 2.0), 0.0) << "votes = panicle + background pixels";
  }

  // The paper's coarse rule on the same votes: it must also work, and the default majority
  // rule (measured here: IoU 0.933 against 0.887) must not be worse.
  RunOptions paper_rule = TruthMaskRun(plant, scratch / "paper");
  paper_rule.segmentation.classify.coarse_rule = segmentation3d::CoarseRule::kMaskPoint;
  RunPipeline(paper_rule);
  const evaluation::Metrics3d paper = evaluation::EvaluatePanicleFiles(
      scratch / "out" / "SRM.ply", scratch / "paper" / "PM.ply", plant / "truth" / "voxels.ply", TestGrid());
  std::printf("majority IoU %.4f, mask-point IoU %.4f\n", m.iou, paper.iou);
  EXPECT_GE(paper.iou, 0.85);
  EXPECT_GE(m.iou, paper.iou);
  EXPECT_GT(report["peak_rss_bytes"].get<std::uint64_t>(), 0u);
  ExpectPanicleInstances(plant, scratch / "out", r, report);
}

// With a model, run votes with the masks its segmentation keeps in memory; they must vote
// exactly as the mask files it wrote do when given back with --panicle-masks. An untrained
// net at a low threshold marks plenty of pixels, which is all this needs.
TEST(Run, ModelMasksVoteAsTheirFilesDo) {
  const fs::path plant = Plant();
  testing::ScratchDir scratch;
  const RunResult a = RunPipeline(UntrainedModelRun(plant, scratch, {600, 400}, scratch / "model"));
  RunOptions with_files = TruthMaskRun(plant, scratch / "files");
  with_files.panicle_masks_dir = scratch / "model" / "masks" / "panicle";
  const RunResult b = RunPipeline(with_files);
  EXPECT_GT(a.mask_points, 0u);
  EXPECT_EQ(a.mask_points, b.mask_points);
  EXPECT_EQ(a.pm, b.pm);
  const PointCloud pm_a = ReadPly(scratch / "model" / "PM.ply"), pm_b = ReadPly(scratch / "files" / "PM.ply");
  EXPECT_EQ(pm_a.points, pm_b.points);
}

// The standalone `segment`, as first typed (no --silhouettes), writes the masks `run`
// votes with: run computes the views' silhouettes with the same eq. 1 options, and at
// the model's training scale (here the views' own, so no rescaling blurs an edge) the
// masks agree pixel for pixel. --no-silhouettes keeps the booth pixels an untrained net
// marks.
TEST(Run, SegmentWithoutSilhouettesWritesRunsVotingMasks) {
  const fs::path plant = Plant();
  testing::ScratchDir scratch;
  RunOptions o = UntrainedModelRun(plant, scratch, {1200, 800}, scratch / "run");
  o.panicle_views = 2;  // views 0 and 9
  RunPipeline(o);
  fs::create_directories(scratch / "views");
  for (const char* name : {"view_000.jpg", "view_009.jpg"}) {
    fs::create_symlink(plant / "images" / name, scratch / "views" / name);
  }
  const std::string common = "-q segment --model " + (scratch / "model.pt").string() + " --images " +
                             (scratch / "views").string() + " --panicle-threshold 0.3 --out ";
  const testing::CommandResult segment = testing::RunCli(common + (scratch / "segment").string(), scratch.path());
  ASSERT_EQ(segment.exit_code, 0) << segment.stderr_text;
  const testing::CommandResult raw =
      testing::RunCli(common + (scratch / "raw").string() + " --no-silhouettes", scratch.path());
  ASSERT_EQ(raw.exit_code, 0) << raw.stderr_text;
  for (const char* stem : {"view_000", "view_009"}) {
    const std::string png = std::string(stem) + ".png";
    const cv::Mat voted = ReadMask(scratch / "run" / "masks" / "panicle" / png);
    const cv::Mat silhouette = ReadMask(scratch / "run" / "masks" / "silhouette" / png);
    const cv::Mat standalone = ReadMask(scratch / "segment" / png, voted.size());
    EXPECT_GT(cv::countNonZero(voted), 0) << stem;
    EXPECT_EQ(cv::countNonZero(standalone != voted), 0) << stem;
    EXPECT_EQ(cv::countNonZero(standalone & ~silhouette), 0) << stem;
    EXPECT_GT(cv::countNonZero(ReadMask(scratch / "raw" / png, voted.size()) & ~silhouette), 0) << stem;
  }
}

TEST(Run, FewerVotingViewsStillFindPanicles) {
  const fs::path plant = Plant();
  testing::ScratchDir scratch;
  RunOptions o = TruthMaskRun(plant, scratch / "out");
  o.panicle_views = 3;
  const RunResult r = RunPipeline(o);
  EXPECT_EQ(r.voting_views, 3u);
  EXPECT_GT(r.pm, 0u);
  EXPECT_EQ(EvenlySpacedViews(90, 9), (std::vector<std::size_t>{0, 10, 20, 30, 40, 50, 60, 70, 80}));
}

TEST(Run, BadInputIsRejectedAndLeavesNoOutput) {
  const fs::path plant = Plant();
  testing::ScratchDir scratch;
  RunOptions o = TruthMaskRun(plant, scratch / "out");
  o.panicle_views = 19;
  EXPECT_THROW(RunPipeline(o), InputError) << "more voting views than views";
  o.panicle_views = -1;
  EXPECT_THROW(RunPipeline(o), InputError);
  o.panicle_views = 0;
  fs::create_directories(scratch / "few-masks");
  fs::copy_file(plant / "masks" / "panicle" / "view_000.png", scratch / "few-masks" / "view_000.png");
  o.panicle_masks_dir = scratch / "few-masks";
  EXPECT_THROW(RunPipeline(o), InputError) << "masks missing for some views";
  o.panicle_masks_dir.clear();
  EXPECT_THROW(RunPipeline(o), InputError) << "neither a model nor masks";
  EXPECT_FALSE(fs::exists(scratch / "out"));
  for (const auto& entry : fs::directory_iterator(scratch.path())) {
    EXPECT_EQ(entry.path().filename().string().find("out.partial"), std::string::npos) << "staging left behind";
  }
}

// Masks are named by the view's stem, so view_000.jpg and view_000.png would vote with one
// mask (and race for it): rejected, naming the stem, before any output is written.
TEST(Run, ViewsSharingAStemAreRejected) {
  const fs::path plant = Plant();
  testing::ScratchDir scratch;
  fs::create_directories(scratch / "images");
  for (const auto& entry : fs::directory_iterator(plant / "images")) {
    fs::create_symlink(entry.path(), scratch / "images" / entry.path().filename());
  }
  cv::imwrite((scratch / "images" / "view_000.png").string(), cv::imread((plant / "images" / "view_000.jpg").string()));
  std::ifstream in(plant / "timestamps.txt");
  std::ofstream out(scratch / "timestamps.txt");
  for (std::string line; std::getline(in, line);) {
    out << line << "\n";
    if (line.rfind("view_000.jpg ", 0) == 0) out << "view_000.png " << std::stoll(line.substr(13)) + 1000 << "\n";
  }
  out.close();
  RunOptions o = TruthMaskRun(plant, scratch / "out");
  o.reconstruct.images_dir = scratch / "images";
  o.reconstruct.views.timestamps = scratch / "timestamps.txt";
  try {
    RunPipeline(o);
    FAIL() << "accepted two views named view_000";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("view_000"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(scratch / "out"));
}

}  // namespace
}  // namespace panicle3d::pipeline
