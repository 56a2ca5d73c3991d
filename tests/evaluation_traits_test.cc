// `evaluate traits` on a hand-made run and truth whose answer is known, and its errors.
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/evaluation/traits_metrics.h"
#include "panicle3d/traits/panicle_table.h"
#include "test_support.h"

namespace panicle3d::evaluation {
namespace {

namespace fs = std::filesystem;

TEST(TraitAgreement, MaeRrmseAndR2) {
  const TraitAgreement a = Agreement("x", {1, 2, 3}, {1, 2, 4});
  EXPECT_EQ(a.n, 3u);
  EXPECT_NEAR(a.mae, 1.0 / 3, 1e-12);
  EXPECT_NEAR(a.rrmse, std::sqrt(1.0 / 3) / (7.0 / 3), 1e-12);
  EXPECT_NEAR(a.r2, 1.0 - 1.0 / (42.0 / 9), 1e-12);
  EXPECT_DOUBLE_EQ(Agreement("x", {5, 6}, {5, 6}).r2, 1.0);
}

// A 20-voxel column on a 1 mm grid; its upper half is panicle 1 in both the run and the
// truth, with the neck at z = 10 and the tip at z = 19.
class TraitsEvaluationTest : public testing::ScratchTest {
 protected:
  void SetUp() override {
    fs::create_directories(dir_ / "run");
    fs::create_directories(dir_ / "truth");
    nlohmann::json report = {
        {"options", {{"grid_origin", {0.0, 0.0, 0.0}}, {"grid_dims", {4, 4, 32}}, {"voxel_mm", 1.0}}}};
    WriteText("run/report.json", report.dump());
    PointCloud srm, pm, truth;
    std::vector<double> pm_ids, labels, truth_ids;
    for (int z = 0; z < 20; ++z) {
      const Eigen::Vector3f p(0.5f, 0.5f, float(z) + 0.5f);
      srm.points.push_back(p);
      truth.points.push_back(p);
      labels.push_back(z >= 10);
      truth_ids.push_back(z >= 10 ? 1 : 0);
      if (z >= 10) pm.points.push_back(p), pm_ids.push_back(1);
    }
    pm.scalars.push_back({"panicle", PlyScalarType::kInt, pm_ids});
    truth.scalars.push_back({"label", PlyScalarType::kUChar, labels});
    truth.scalars.push_back({"panicle", PlyScalarType::kInt, truth_ids});
    WritePly(dir_ / "run" / "SRM.ply", srm);
    WritePly(dir_ / "run" / "PM.ply", pm);
    WritePly(dir_ / "truth" / "voxels.ply", truth);
    traits::PanicleTraits t;
    t.panicle = 1;
    t.voxels = 10;
    t.volume_mm3 = 10;
    t.length_mm = 9.5;
    t.base_mm = {0.5, 0.5, 10.5};
    t.tip_mm = {0.5, 0.5, 19.5};
    t.primary_branches = 2;
    traits::WritePanicleTable(dir_ / "run" / "panicles.csv", {t});
    const nlohmann::json panicles = {{"panicles",
                                      {{{"panicle", 1},
                                        {"base_mm", {0.5, 0.5, 10.0}},
                                        {"tip_mm", {0.5, 0.5, 20.0}},
                                        {"length_mm", 10.0},
                                        {"primary_branches", 3}}}}};
    WriteText("truth/panicles.json", panicles.dump());
    options_.pred_dir = dir_ / "run";
    options_.truth_dir = dir_ / "truth";
  }
  std::string Error() const {
    try {
      EvaluateTraits(options_);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  }
  EvaluateTraitsOptions options_;
};

TEST_F(TraitsEvaluationTest, MatchesThePanicleAndComparesItsTraits) {
  options_.json_path = dir_ / "traits.json";
  const TraitsEvaluation e = EvaluateTraits(options_);
  EXPECT_EQ(e.count_error, 0);
  ASSERT_EQ(e.matches.size(), 1u);
  EXPECT_DOUBLE_EQ(e.matches[0].iou, 1.0);
  EXPECT_DOUBLE_EQ(e.matches[0].neck_mm, 0.5);
  ASSERT_EQ(e.traits.size(), 4u);
  EXPECT_DOUBLE_EQ(e.traits[0].mae, 0.5);  // length 9.5 against 10
  EXPECT_DOUBLE_EQ(e.traits[1].mae, 0.0);  // 10 voxels of 1 mm^3 on both sides
  EXPECT_DOUBLE_EQ(e.traits[2].mae, 1.0);  // 2 branches against 3
  EXPECT_TRUE(e.unmatched_predicted.empty() && e.unmatched_truth.empty());
  EXPECT_EQ(nlohmann::json::parse(Slurp(dir_ / "traits.json")).at("matches").size(), 1u);
}

TEST_F(TraitsEvaluationTest, FarPanicleIsUnmatched) {
  options_.match_mm = 0.5;  // the tips are 0.5 mm apart, the necks 0.5 mm
  const TraitsEvaluation e = EvaluateTraits(options_);
  EXPECT_TRUE(e.matches.empty());
  EXPECT_EQ(e.unmatched_predicted, std::vector<std::uint32_t>{1});
  EXPECT_EQ(e.unmatched_truth, std::vector<std::uint32_t>{1});
  EXPECT_TRUE(e.traits.empty());
}

TEST_F(TraitsEvaluationTest, MissingPiecesAreOneLineErrorsNamingTheFile) {
  PointCloud old_truth = ReadPly(dir_ / "truth" / "voxels.ply");
  old_truth.scalars.pop_back();  // an older simulator: label only
  WritePly(dir_ / "truth" / "voxels.ply", old_truth);
  EXPECT_NE(Error().find("truth/voxels.ply: has no 'panicle' property"), std::string::npos) << Error();
  const std::string truth_json = Slurp(dir_ / "truth" / "panicles.json");
  fs::remove(dir_ / "truth" / "panicles.json");
  EXPECT_NE(Error().find("truth/panicles.json: cannot read"), std::string::npos) << Error();
  WriteText("truth/panicles.json", truth_json);

  fs::remove(dir_ / "run" / "panicles.csv");
  const std::string missing = Error();
  EXPECT_NE(missing.find("run/panicles.csv: cannot read"), std::string::npos) << missing;
  EXPECT_EQ(missing.find('\n'), std::string::npos);
  const testing::CommandResult cli = testing::RunCli(
      "evaluate traits --pred " + (dir_ / "run").string() + " --truth " + (dir_ / "truth").string(), dir_);
  EXPECT_EQ(cli.exit_code, 1);
  EXPECT_NE(cli.stderr_text.find("panicles.csv"), std::string::npos) << cli.stderr_text;
}

TEST_F(TraitsEvaluationTest, PanicleIdsBeyondTheTableAreRejected) {
  PointCloud pm = ReadPly(dir_ / "run" / "PM.ply");
  pm.scalars[0].values.back() = 2;  // panicles.csv has one row
  WritePly(dir_ / "run" / "PM.ply", pm);
  EXPECT_NE(Error().find("run/PM.ply: point 9 has panicle 2"), std::string::npos) << Error();
}

TEST_F(TraitsEvaluationTest, RunWithoutInstancesIsRejected) {
  PointCloud pm = ReadPly(dir_ / "run" / "PM.ply");
  pm.scalars.clear();
  WritePly(dir_ / "run" / "PM.ply", pm);
  EXPECT_NE(Error().find("run/PM.ply: has no 'panicle' property"), std::string::npos) << Error();
}

}  // namespace
}  // namespace panicle3d::evaluation
