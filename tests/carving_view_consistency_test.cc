// The view-consistency measures: the hierarchical count of what each view carves alone
// against a voxel-by-voxel count, and the robust z-scores against hand computations.
#include <algorithm>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/sfs.h"
#include "panicle3d/carving/sole_carving.h"
#include "panicle3d/carving/view_consistency.h"
#include "panicle3d/carving/voxel_test.h"
#include "panicle3d/core/error.h"
#include "panicle3d/simulation/simulated_rig.h"

namespace panicle3d::carving {
namespace {

// Views of a few balls from evenly spaced angles over `turn_deg`; view `shifted` sees them
// 6 px to the right, as a moved camera would.
std::vector<CarvingView> BallViews(int views, int shifted, std::mt19937* rng, double turn_deg = 360.0) {
  simulation::SimulatedRigOptions ro;
  ro.width = 240;
  ro.height = 160;
  const Rig rig = simulation::MakeSimulatedRig(ro);
  std::uniform_real_distribution<double> xy(-100, 100), z(250, 600), r(20, 60);
  std::vector<std::pair<Eigen::Vector3d, double>> balls;
  for (int b = 0; b < 4; ++b) balls.push_back({{xy(*rng), xy(*rng), z(*rng)}, r(*rng)});
  std::vector<CarvingView> out;
  for (int v = 0; v < views; ++v) {
    const double theta = turn_deg * v / views;
    const Eigen::Isometry3d pose = rig.CameraFromPlant(theta);
    cv::Mat mask = cv::Mat::zeros(rig.camera.height, rig.camera.width, CV_8UC1);
    for (const auto& [centre, radius] : balls) {
      const Eigen::Vector3d c = pose * centre;
      const Eigen::Vector2d p = rig.camera.Project(c);
      const int px = int(radius * rig.camera.fx / c.z());
      cv::circle(mask, cv::Point(int(p.x()) + (v == shifted ? 6 : 0), int(p.y())), px, 255, cv::FILLED);
    }
    out.emplace_back("view_" + std::to_string(v), rig.camera, pose, mask);
  }
  return out;
}

// Every voxel against every view: how many views reject it.
SoleCarving CountVoxelByVoxel(const std::vector<CarvingView>& views, const SfsOptions& o) {
  SoleCarving result;
  result.carved_alone.assign(views.size(), 0);
  std::vector<GridInView> in_views;
  for (const CarvingView& view : views) in_views.emplace_back(view, o.grid);
  for (int k = 0; k < o.grid.dims.z(); ++k)
    for (int j = 0; j < o.grid.dims.y(); ++j)
      for (int i = 0; i < o.grid.dims.x(); ++i) {
        int rejecting = 0, last = -1;
        for (std::size_t v = 0; v < views.size() && rejecting < 2; ++v) {
          if (Survives(views[v], in_views[v].At(in_views[v].RowStart(j, k), i), o.outside_image_carves)) continue;
          ++rejecting;
          last = int(v);
        }
        if (rejecting == 0) ++result.survivors;
        if (rejecting == 1) ++result.carved_alone[std::size_t(last)];
      }
  return result;
}

TEST(CarvingViewConsistency, SoleCarvingEqualsTheVoxelByVoxelCount) {
  std::mt19937 rng(5);
  for (int scene = 0; scene < 4; ++scene) {
    const std::vector<CarvingView> views = BallViews(8 + scene, scene, &rng);
    SfsOptions o;
    o.grid.origin_mm = {-200, -200, 170};
    o.grid.dims = {64, 64, 64};
    o.grid.voxel_mm = 400.0 / 64;
    o.outside_image_carves = scene % 2 == 1;
    o.top_cell_voxels = scene < 2 ? 48 : 16;
    o.leaf_cell_voxels = scene == 3 ? 4 : 12;
    o.voxel_test = scene == 2 ? VoxelTestKernel::kScalar : FastestVoxelTestKernel();
    const SoleCarving reference = CountVoxelByVoxel(views, o);
    const SoleCarving fast = CountSoleCarving(views, o);
    EXPECT_EQ(fast.carved_alone, reference.carved_alone) << "scene " << scene;
    EXPECT_EQ(fast.survivors, reference.survivors) << "scene " << scene;
    EXPECT_EQ(fast.survivors, CarveHierarchical(views, o).indices.size()) << "scene " << scene;
    // The shifted view carves far more on its own than any other.
    const auto most = std::max_element(fast.carved_alone.begin(), fast.carved_alone.end());
    EXPECT_EQ(most - fast.carved_alone.begin(), scene) << "scene " << scene;
  }
}

std::vector<ViewMeasures> EvenMeasures(int views) {
  std::vector<ViewMeasures> m;
  for (int v = 0; v < views; ++v) {
    // Unexplained 10 % +- 0.5 %, carved alone 100-109 voxels of 10 000.
    m.push_back({"v" + std::to_string(v), 10000, std::uint64_t(1000 + 50 * (v % 3 - 1)), std::uint64_t(100 + v)});
  }
  return m;
}

TEST(CarvingViewConsistency, RobustZScoresFlagTheOutlierOnly) {
  std::vector<ViewMeasures> m = EvenMeasures(11);
  m[4].carved_alone = 1100;        // 11 % of the plant alone
  m[7].unexplained_pixels = 3000;  // 30 % of its silhouette
  const ViewConsistency c = AssessViews(m, 10000, {});
  ASSERT_TRUE(c.assessed);
  EXPECT_EQ(c.inconsistent, (std::vector<std::size_t>{4, 7}));
  // Carved-alone shares: median 0.0106 (the sixth of 100..110 without 104, with 0.11),
  // MAD tiny, so the floor 0.005 is the scale.
  EXPECT_NEAR(c.views[4].carved_alone_share, 0.11, 1e-12);
  EXPECT_NEAR(c.views[4].carved_alone_z, (0.11 - 0.0106) / kCarvedAloneScaleFloor, 1e-9);
  // Unexplained shares: 0.095, 0.1, 0.105 repeating; median 0.1, MAD 0.005, and
  // 1.4826 * 0.005 = 0.0074 is below the floor 0.01, which is the scale.
  EXPECT_NEAR(c.views[7].unexplained_z, (0.3 - 0.1) / kUnexplainedScaleFloor, 1e-9);
  EXPECT_NEAR(c.views[0].unexplained_z, (0.095 - 0.1) / kUnexplainedScaleFloor, 1e-9);
  const std::string warning = InconsistentViewWarning(m[4], c.views[4], {});
  EXPECT_EQ(warning.rfind("v4: inconsistent with the other views: it alone carves 11.0 % of the plant", 0), 0u)
      << warning;
  EXPECT_NE(InconsistentViewWarning(m[7], c.views[7], {}).find("a hand"), std::string::npos);
}

TEST(CarvingViewConsistency, AWideSpreadIsItsOwnScale) {
  std::vector<ViewMeasures> m;
  for (int v = 0; v < 9; ++v) m.push_back({"v" + std::to_string(v), 1000, std::uint64_t(100 * v), 0});
  // Shares 0, 0.1, ..., 0.8: median 0.4, MAD 0.2, scale 0.29652.
  const ViewConsistency c = AssessViews(m, 100, {});
  EXPECT_TRUE(c.inconsistent.empty());
  EXPECT_NEAR(c.views[8].unexplained_z, 0.4 / (1.4826 * 0.2), 1e-9);
}

TEST(CarvingViewConsistency, ViewsWithoutSilhouetteAndSmallSetsAreNotJudged) {
  std::vector<ViewMeasures> m = EvenMeasures(8);
  m[2] = {"empty", 0, 0, 9000};  // carves everything it sees: warned about elsewhere
  ViewConsistency c = AssessViews(m, 10000, {});
  ASSERT_TRUE(c.assessed);
  EXPECT_TRUE(c.inconsistent.empty());
  EXPECT_EQ(c.views[2].carved_alone_z, 0.0);

  m.resize(kMinViewsChecked);  // one of them empty: one view short
  c = AssessViews(m, 10000, {});
  EXPECT_FALSE(c.assessed);
  EXPECT_NE(c.not_assessed.find("at least 6"), std::string::npos) << c.not_assessed;

  ViewCheckOptions off;
  off.max_z = 0;
  c = AssessViews(EvenMeasures(12), 10000, off);
  EXPECT_FALSE(c.assessed);
  EXPECT_TRUE(c.inconsistent.empty());
}

TEST(CarvingViewConsistency, TheEndsOfAPartialTurnAreItsEdges) {
  std::mt19937 rng(3);
  const std::vector<bool> full = TurnEdgeViews(BallViews(12, -1, &rng));
  EXPECT_EQ(std::count(full.begin(), full.end(), true), 0);
  // 10 views 10 deg apart, over 90 deg: a gap of 270 deg between the last and the first.
  const std::vector<bool> partial = TurnEdgeViews(BallViews(10, -1, &rng, 100.0));
  for (std::size_t v = 0; v < partial.size(); ++v) EXPECT_EQ(partial[v], v == 0 || v == 9) << v;

  // An edge view that carves much alone is not flagged for it; its unexplained share
  // still can flag it.
  std::vector<ViewMeasures> m = EvenMeasures(10);
  m[0].carved_alone = 1100;
  m[0].at_turn_edge = true;
  ViewConsistency c = AssessViews(m, 10000, {});
  EXPECT_GT(c.views[0].carved_alone_z, 6.0);
  EXPECT_TRUE(c.inconsistent.empty());
  m[0].unexplained_pixels = 3000;
  c = AssessViews(m, 10000, {});
  EXPECT_EQ(c.inconsistent, (std::vector<std::size_t>{0}));
}

TEST(CarvingViewConsistency, OptionsAreChecked) {
  ViewCheckOptions o;
  o.max_z = -1;
  EXPECT_THROW(o.Check(), InputError);
  o.max_z = 0;
  o.drop_inconsistent = true;
  EXPECT_THROW(o.Check(), InputError);
  o.max_z = 6;
  EXPECT_NO_THROW(o.Check());
}

}  // namespace
}  // namespace panicle3d::carving
