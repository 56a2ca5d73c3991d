#include <map>

#include <gtest/gtest.h>

#include "panicle3d/core/error.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/evaluation/metrics3d.h"
#include "test_support.h"

namespace panicle3d::evaluation {
namespace {

TEST(Metrics3d, IouAgainstItselfIsOneAndAgainstAPerturbationIsHandComputed) {
  const std::vector<std::uint8_t> truth{1, 1, 1, 1, 0, 0, 0, 0, 0, 0};
  EXPECT_DOUBLE_EQ(ComparePanicleLabels(truth, truth).iou, 1.0);
  // Flip one panicle voxel to plant (FN) and two plant voxels to panicle (FP).
  const std::vector<std::uint8_t> predicted{1, 1, 1, 0, 1, 1, 0, 0, 0, 0};
  const Metrics3d m = ComparePanicleLabels(predicted, truth);
  EXPECT_EQ(m.tp, 3u);
  EXPECT_EQ(m.fp, 2u);
  EXPECT_EQ(m.fn, 1u);
  EXPECT_EQ(m.tn, 4u);
  EXPECT_DOUBLE_EQ(m.iou, 3.0 / 6.0);
  EXPECT_DOUBLE_EQ(m.precision, 3.0 / 5.0);
  EXPECT_DOUBLE_EQ(m.recall, 3.0 / 4.0);
  EXPECT_NEAR(m.f_measure, 2 * 0.6 * 0.75 / 1.35, 1e-12);
}

TEST(Metrics3d, HullExcessTakesTheNearestTruthLabel) {
  VoxelGrid grid;
  grid.dims = {32, 32, 32};
  grid.origin_mm = {0, 0, 0};
  // Truth: a plant voxel at x = 5 and a panicle voxel at x = 12 (row y = z = 8).
  const std::vector<std::uint64_t> truth{grid.Index(5, 8, 8), grid.Index(12, 8, 8)};
  const std::vector<std::uint8_t> truth_panicle{0, 1};
  std::vector<std::uint64_t> srm{grid.Index(5, 8, 8),  grid.Index(7, 8, 8),  grid.Index(10, 9, 8),
                                 grid.Index(12, 8, 8), grid.Index(20, 8, 8), grid.Index(30, 30, 30)};
  std::sort(srm.begin(), srm.end());
  std::uint64_t transferred = 0;
  const std::vector<std::uint8_t> labels = TransferTruthLabels(grid, srm, truth, truth_panicle, 16, &transferred);
  std::map<std::uint64_t, int> by_index;
  for (std::size_t i = 0; i < srm.size(); ++i) by_index[srm[i]] = labels[i];
  EXPECT_EQ(by_index[grid.Index(5, 8, 8)], 0);
  EXPECT_EQ(by_index[grid.Index(7, 8, 8)], 0);   // 2 from plant, 5 from panicle
  EXPECT_EQ(by_index[grid.Index(10, 9, 8)], 1);  // sqrt(5) from panicle, sqrt(26) from plant
  EXPECT_EQ(by_index[grid.Index(12, 8, 8)], 1);
  EXPECT_EQ(by_index[grid.Index(20, 8, 8)], 1);
  EXPECT_EQ(by_index[grid.Index(30, 30, 30)], 0) << "nothing within 16 voxels: plant";
  EXPECT_EQ(transferred, 4u);
}

TEST(Metrics3d, EvaluatesPlyFilesAndRejectsAPmOutsideTheSrm) {
  testing::ScratchDir scratch;
  VoxelGrid grid;  // the default 1 mm grid
  auto cloud = [&](const std::vector<Eigen::Vector3i>& voxels, const std::vector<double>& labels = {}) {
    PointCloud c;
    for (const auto& v : voxels) c.points.push_back(grid.Centre(v.x(), v.y(), v.z()).cast<float>());
    if (!labels.empty()) c.scalars.push_back({"label", PlyScalarType::kUChar, labels});
    return c;
  };
  WritePly(scratch / "srm.ply", cloud({{500, 500, 300}, {501, 500, 300}, {502, 500, 300}, {503, 500, 300}}));
  WritePly(scratch / "pm.ply", cloud({{502, 500, 300}, {503, 500, 300}}));
  WritePly(scratch / "truth.ply", cloud({{500, 500, 300}, {501, 500, 300}, {503, 500, 300}}, {0, 1, 1}));
  const Metrics3d m = EvaluatePanicleFiles(scratch / "srm.ply", scratch / "pm.ply", scratch / "truth.ply", grid);
  // 502 is not in the truth: its nearest truth voxels (501 and 503) are both panicle.
  EXPECT_EQ(m.tp, 2u);
  EXPECT_EQ(m.fn, 1u);
  EXPECT_EQ(m.fp, 0u);
  EXPECT_DOUBLE_EQ(m.iou, 2.0 / 3.0);
  EXPECT_EQ(m.labels_transferred, 1u);
  WritePly(scratch / "bad_pm.ply", cloud({{600, 500, 300}}));
  EXPECT_THROW(EvaluatePanicleFiles(scratch / "srm.ply", scratch / "bad_pm.ply", scratch / "truth.ply", grid),
               InputError);
  EXPECT_THROW(EvaluatePanicleFiles(scratch / "srm.ply", scratch / "pm.ply", scratch / "srm.ply", grid), InputError)
      << "truth without labels";
  WritePly(scratch / "truth7.ply", cloud({{500, 500, 300}, {501, 500, 300}}, {0, 7}));
  EXPECT_THROW(EvaluatePanicleFiles(scratch / "srm.ply", scratch / "pm.ply", scratch / "truth7.ply", grid), InputError)
      << "a label other than 0 and 1";

  // Clouds made on a 4 mm grid, evaluated on the default 1 mm one: their points are not
  // 1 mm voxel centres, and the IoU would mean nothing.
  VoxelGrid coarse;
  coarse.voxel_mm = 4;
  coarse.dims = {256, 256, 250};
  PointCloud srm4, pm4;
  srm4.points = {coarse.Centre(125, 125, 75).cast<float>(), coarse.Centre(126, 125, 75).cast<float>()};
  pm4.points = {srm4.points[0]};
  WritePly(scratch / "srm4.ply", srm4);
  WritePly(scratch / "pm4.ply", pm4);
  EXPECT_NO_THROW(EvaluatePanicleFiles(scratch / "srm4.ply", scratch / "pm4.ply", scratch / "truth.ply", coarse))
      << "1 mm truth on a 4 mm grid is allowed";
  try {
    EvaluatePanicleFiles(scratch / "srm4.ply", scratch / "pm4.ply", scratch / "truth.ply", grid);
    FAIL() << "4 mm clouds accepted on the 1 mm grid";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("srm4.ply"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace panicle3d::evaluation
