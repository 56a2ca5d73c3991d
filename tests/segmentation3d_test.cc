#include <set>

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"
#include "panicle3d/evaluation/metrics3d.h"
#include "panicle3d/segmentation3d/classify.h"
#include "panicle3d/segmentation3d/panicle_segmentation.h"
#include "panicle3d/segmentation3d/supervoxels.h"
#include "panicle3d/segmentation3d/voting.h"

namespace panicle3d::segmentation3d {
namespace {

TEST(Voting, HandBuiltSceneGivesHandComputedScores) {
  const std::vector<std::uint64_t> srm{10, 20, 30, 40};
  VoteAccumulator votes;
  // View A: 6 pixels in a 3x2 image; pixels 0, 2, 3, 4 are panicle.
  cv::Mat mask_a = (cv::Mat_<std::uint8_t>(2, 3) << 255, 0, 255, 255, 255, 0);
  votes.AddView({{0, 10}, {1, 10}, {2, 20}, {3, 30}, {4, 30}, {5, 30}}, mask_a);
  // View B: all background.
  cv::Mat mask_b = cv::Mat::zeros(2, 3, CV_8UC1);
  votes.AddView({{0, 20}, {1, 40}}, mask_b);
  const VoxelVotes tally = votes.Tally(srm);
  EXPECT_EQ(tally.score, (std::vector<std::int32_t>{0, 0, 1, -1}));
  EXPECT_EQ(tally.votes, (std::vector<std::int32_t>{2, 2, 3, 1}));
  // A voxel whose run of pixels is interrupted by another voxel's within one view.
  cv::Mat mask_c = (cv::Mat_<std::uint8_t>(1, 3) << 255, 0, 255);
  votes.AddView({{0, 40}, {1, 10}, {2, 40}}, mask_c);
  const VoxelVotes again = votes.Tally(srm);
  EXPECT_EQ(again.score, (std::vector<std::int32_t>{-1, 0, 1, 1}));
  EXPECT_EQ(again.votes, (std::vector<std::int32_t>{3, 2, 3, 3}));
  votes.AddView({{0, 15}}, mask_b);
  EXPECT_THROW(votes.Tally(srm), InternalError) << "a voxel outside the SRM";
}

// Supervoxel votes where each mask point is one panicle pixel and nothing else voted: both
// coarse rules then agree, so the internal-rule tests below hold for either.
SupervoxelVotes MaskPoints(const std::vector<std::uint32_t>& mask_points) {
  SupervoxelVotes v;
  v.mask_points = mask_points;
  v.score.assign(mask_points.begin(), mask_points.end());
  v.votes.assign(mask_points.begin(), mask_points.end());
  return v;
}

TEST(Classify, DominantDirectionIsTheLargestAxisWithSign) {
  EXPECT_EQ(DominantDirection({3, 1, -2}), 0);
  EXPECT_EQ(DominantDirection({-3, 1, -2}), 1);
  EXPECT_EQ(DominantDirection({0.5, 2, -1}), 2);
  EXPECT_EQ(DominantDirection({0, -2, 1}), 3);
  EXPECT_EQ(DominantDirection({0, 0, 5}), 4);
  EXPECT_EQ(DominantDirection({1, 0, -5}), 5);
  EXPECT_EQ(DominantDirection({2, 2, 0}), 0) << "ties go to the lower axis";
}

// A hidden core surrounded on several sides, as the inside of a panicle is.
TEST(Classify, InternalRuleNeedsThreeDistinctDirections) {
  Supervoxels s;
  s.centroids = {{0, 0, 0}, {5, 0, 0}, {-5, 0, 0}, {0, 5, 0}, {0, -5, 0}, {0, 0, 5}, {0, 0, -5}};
  for (std::uint32_t n = 1; n < 7; ++n) s.edges.emplace_back(0, n);
  s.label = {0, 1, 2, 3, 4, 5, 6};
  // Panicle on +x, -x and +y: three directions -> the core becomes panicle.
  Classification c = ClassifySupervoxels(s, MaskPoints({0, 1, 1, 1, 0, 0, 0}));
  EXPECT_EQ(c.panicle[0], 2);
  EXPECT_EQ(c.coarse, 3u);
  EXPECT_EQ(c.internal, 1u);
  // Only +x and -x: two directions are not enough.
  c = ClassifySupervoxels(s, MaskPoints({0, 1, 1, 0, 0, 0, 0}));
  EXPECT_EQ(c.panicle[0], 0);
  // Two neighbours in the same direction count once.
  s.centroids.push_back({6, 1, 0});
  s.edges.emplace_back(0, 7);
  c = ClassifySupervoxels(s, MaskPoints({0, 1, 0, 1, 0, 0, 0, 1}));
  EXPECT_EQ(c.panicle[0], 0) << "+x, +y, +x is two directions";
  c = ClassifySupervoxels(s, MaskPoints({0, 1, 0, 1, 0, 1, 0, 1}));
  EXPECT_EQ(c.panicle[0], 2) << "+x, +y, +z, +x is three";
  ClassifyOptions strict;
  strict.min_directions = 4;
  EXPECT_EQ(ClassifySupervoxels(s, MaskPoints({0, 1, 1, 1, 0, 0, 0, 0}), strict).panicle[0], 0);
}

TEST(Classify, PoolVotesSumsEachSupervoxelsVoxels) {
  Supervoxels s;
  s.centroids = {{0, 0, 0}, {5, 0, 0}};
  s.label = {0, 1, 0, 1, 0};
  VoxelVotes votes;
  votes.score = {2, -1, -3, 0, 1};
  votes.votes = {2, 3, 5, 2, 1};
  const SupervoxelVotes pooled = PoolVotes(s, votes);
  EXPECT_EQ(pooled.mask_points, (std::vector<std::uint32_t>{2, 0}));
  EXPECT_EQ(pooled.score, (std::vector<std::int64_t>{0, -1}));
  EXPECT_EQ(pooled.votes, (std::vector<std::int64_t>{8, 5}));
  votes.votes.pop_back();
  EXPECT_THROW(PoolVotes(s, votes), InternalError);
}

// Unconnected supervoxels, so only the coarse step decides.
TEST(Classify, CoarseRulesMaskPointAgainstMajority) {
  Supervoxels s;
  s.centroids = {{0, 0, 0}, {10, 0, 0}, {20, 0, 0}, {30, 0, 0}, {40, 0, 0}};
  s.label = {0, 1, 2, 3, 4};
  SupervoxelVotes v;
  v.mask_points = {1, 0, 0, 2, 0};
  v.score = {-8, 0, -1, 2, 0};  // 0: one stray panicle voxel among background; 1: a tie
  v.votes = {12, 4, 4, 6, 0};   // 4: never seen
  ClassifyOptions paper;
  paper.coarse_rule = CoarseRule::kMaskPoint;
  EXPECT_EQ(ClassifySupervoxels(s, v, paper).panicle, (std::vector<std::uint8_t>{1, 0, 0, 1, 0}));
  const ClassifyOptions majority;
  ASSERT_EQ(majority.coarse_rule, CoarseRule::kMajority) << "the default";
  EXPECT_EQ(ClassifySupervoxels(s, v, majority).panicle, (std::vector<std::uint8_t>{0, 0, 0, 1, 0}));
  ClassifyOptions lenient;
  lenient.majority_margin = -0.3;  // -1/4 > -0.3: supervoxel 2 passes; 0/4 too
  EXPECT_EQ(ClassifySupervoxels(s, v, lenient).panicle, (std::vector<std::uint8_t>{0, 1, 1, 1, 0}));
  ClassifyOptions strict;
  strict.majority_margin = 0.5;  // 2/6 < 0.5
  EXPECT_EQ(ClassifySupervoxels(s, v, strict).coarse, 0u);
  for (double bad : {-1.0, 1.0, std::nan("")}) {
    ClassifyOptions o;
    o.majority_margin = bad;
    EXPECT_THROW(o.Check(), InputError) << bad;
  }
  ClassifyOptions named;
  OptionSet set = OptionSet::Declared(&named);
  set.FromJson({{"coarse_rule", "mask-point"}}, "test");
  EXPECT_EQ(named.coarse_rule, CoarseRule::kMaskPoint);
  set.FromJson({{"coarse_rule", "majority"}}, "test");
  EXPECT_EQ(named.coarse_rule, CoarseRule::kMajority);
  EXPECT_THROW(set.FromJson({{"coarse_rule", "paper"}}, "test"), OptionError);
}

TEST(Classify, PassesUntilStablePropagateInward) {
  // A chain of cores: 0 is surrounded by panicle on 3 sides plus core 1, which is itself
  // surrounded on 2 sides plus core 0.
  Supervoxels s;
  s.centroids = {{0, 0, 0}, {0, 0, 10}, {10, 0, 0}, {-10, 0, 0}, {0, 10, 0}, {10, 0, 10}, {-10, 0, 10}};
  s.edges = {{0, 1}, {0, 2}, {0, 3}, {0, 4}, {1, 5}, {1, 6}};
  s.label = {0, 1, 2, 3, 4, 5, 6};
  const SupervoxelVotes mask = MaskPoints({0, 0, 1, 1, 1, 1, 1});
  EXPECT_EQ(ClassifySupervoxels(s, mask).panicle[1], 0) << "one pass (paper)";
  ClassifyOptions until_stable;
  until_stable.internal_passes = 0;
  const Classification c = ClassifySupervoxels(s, mask, until_stable);
  EXPECT_EQ(c.panicle[0], 2);
  EXPECT_EQ(c.panicle[1], 2);
}

carving::Occupancy Boxes(const std::vector<std::pair<Eigen::Vector3i, Eigen::Vector3i>>& boxes) {
  carving::Occupancy o;
  o.grid.dims = {64, 64, 64};
  o.grid.origin_mm = {0, 0, 0};
  for (const auto& [lo, hi] : boxes) {
    for (int k = lo.z(); k <= hi.z(); ++k)
      for (int j = lo.y(); j <= hi.y(); ++j)
        for (int i = lo.x(); i <= hi.x(); ++i) o.indices.push_back(o.grid.Index(i, j, k));
  }
  std::sort(o.indices.begin(), o.indices.end());
  o.indices.erase(std::unique(o.indices.begin(), o.indices.end()), o.indices.end());
  return o;
}

class SupervoxelBackends : public ::testing::TestWithParam<SupervoxelBackend> {};

TEST_P(SupervoxelBackends, LabelEveryVoxelDeterministicallyAndKeepBlobsApart) {
  const carving::Occupancy srm = Boxes({{{2, 2, 2}, {13, 13, 13}}, {{30, 30, 30}, {39, 39, 39}}});
  SupervoxelOptions options;
  options.seed_resolution_mm = 4.0;
  options.backend = GetParam();
  const Supervoxels a = ComputeSupervoxels(srm, options);
  const Supervoxels b = ComputeSupervoxels(srm, options);
  ASSERT_EQ(a.label.size(), srm.indices.size());
  EXPECT_EQ(a.label, b.label) << "VCCS must be deterministic";
  EXPECT_EQ(a.edges, b.edges);
  EXPECT_GT(a.Count(), 10u);
  EXPECT_GT(a.edges.size(), a.Count()) << "each supervoxel of a solid block has several neighbours";
  EXPECT_LT(a.Count(), 400u);
  std::set<std::uint32_t> first, second;
  for (std::size_t i = 0; i < srm.indices.size(); ++i) {
    ASSERT_LT(a.label[i], a.Count());
    (srm.grid.Coordinates(srm.indices[i]).x() < 20 ? first : second).insert(a.label[i]);
  }
  for (std::uint32_t s : first) EXPECT_EQ(second.count(s), 0u) << "a supervoxel spans two separate blobs";
  for (const auto& [p, q] : a.edges) {
    EXPECT_LT(p, q);
    EXPECT_FALSE(first.count(p) && second.count(q)) << "adjacency across the gap";
  }
  carving::Occupancy empty;
  EXPECT_THROW(ComputeSupervoxels(empty, options), InputError);
}

INSTANTIATE_TEST_SUITE_P(GridAndPcl, SupervoxelBackends,
                         ::testing::Values(SupervoxelBackend::kGrid, SupervoxelBackend::kPcl),
                         [](const auto& info) { return info.param == SupervoxelBackend::kGrid ? "grid" : "pcl"; });

// Random sparse voxels touching every face of a small grid: the sweep-built rows equal
// a brute-force 26-neighbour search.
TEST(VoxelNeighbours, SweepsEqualBruteForce) {
  carving::Occupancy o;
  o.grid.dims = {7, 5, 6};
  std::mt19937 random(3);
  for (std::uint64_t i = 0; i < std::uint64_t(7 * 5 * 6); ++i) {
    if (random() % 3 == 0) o.indices.push_back(i);
  }
  const VoxelNeighbours rows = Neighbours26(o);
  ASSERT_EQ(rows.offsets.size(), o.indices.size() + 1);
  for (std::size_t i = 0; i < o.indices.size(); ++i) {
    const Eigen::Vector3i v = o.grid.Coordinates(o.indices[i]);
    std::vector<std::uint32_t> expected;
    for (std::size_t j = 0; j < o.indices.size(); ++j) {
      const Eigen::Vector3i d = (o.grid.Coordinates(o.indices[j]) - v).cwiseAbs();
      if (j != i && d.maxCoeff() <= 1) expected.push_back(std::uint32_t(j));
    }
    const std::vector<std::uint32_t> got(rows.targets.begin() + std::ptrdiff_t(rows.offsets[i]),
                                         rows.targets.begin() + std::ptrdiff_t(rows.offsets[i + 1]));
    EXPECT_EQ(got, expected) << "voxel " << v.transpose();
  }
}

// The grid implementation against PCL on a thin plant-like structure (a stem with
// leaves and a block): similar supervoxel counts and sizes, and both compact.
TEST(Supervoxels, GridMatchesPclStatistics) {
  const carving::Occupancy srm = Boxes({{{30, 30, 0}, {31, 31, 60}},   // stem
                                        {{10, 30, 20}, {50, 31, 21}},  // leaf blade
                                        {{30, 5, 40}, {31, 55, 41}},   // another
                                        {{24, 24, 50}, {37, 37, 63}}});
  SupervoxelOptions options;
  options.seed_resolution_mm = 5.0;
  options.backend = SupervoxelBackend::kGrid;
  const Supervoxels grid = ComputeSupervoxels(srm, options);
  options.backend = SupervoxelBackend::kPcl;
  const Supervoxels pcl = ComputeSupervoxels(srm, options);
  EXPECT_NEAR(double(grid.Count()), double(pcl.Count()), 0.2 * double(pcl.Count()))
      << "grid " << grid.Count() << " vs pcl " << pcl.Count();
  // Compactness: mean distance of a voxel to its supervoxel centroid, relative to PCL's.
  auto spread = [&](const Supervoxels& s) {
    double sum = 0;
    for (std::size_t i = 0; i < srm.indices.size(); ++i) {
      const Eigen::Vector3i v = srm.grid.Coordinates(srm.indices[i]);
      sum += (srm.grid.Centre(v.x(), v.y(), v.z()) - s.centroids[s.label[i]]).norm();
    }
    return sum / double(srm.indices.size());
  };
  EXPECT_LT(spread(grid), 1.25 * spread(pcl)) << spread(grid) << " vs " << spread(pcl);
  EXPECT_LT(spread(grid), options.seed_resolution_mm);
}

// A stem with a thick "panicle" block on top; only the block's outer layer gets votes,
// as only surfaces are seen. The internal rule must recover the block's inside.
TEST(SegmentPanicles, RecoversTheUnseenInsideOfAPanicle) {
  const Eigen::Vector3i lo(20, 20, 30), hi(39, 39, 49);
  carving::Occupancy srm = Boxes({{{25, 25, 2}, {28, 28, 29}}, {lo, hi}});
  VoxelVotes votes;
  votes.score.assign(srm.indices.size(), -1);
  votes.votes.assign(srm.indices.size(), 1);
  std::vector<std::uint8_t> truth(srm.indices.size(), 0);
  surface::SurfaceModel ssrm;
  ssrm.grid = srm.grid;
  for (std::size_t i = 0; i < srm.indices.size(); ++i) {
    const Eigen::Vector3i v = srm.grid.Coordinates(srm.indices[i]);
    const bool in_block = (v.array() >= lo.array()).all() && (v.array() <= hi.array()).all();
    const bool on_block_surface = in_block && ((v.array() == lo.array()).any() || (v.array() == hi.array()).any());
    truth[i] = in_block;
    votes.score[i] = on_block_surface ? 3 : (in_block ? 0 : -2);
    votes.votes[i] = std::abs(votes.score[i]);
    if (on_block_surface || !in_block) {
      ssrm.indices.push_back(srm.indices[i]);
      ssrm.colours.push_back({1, 2, 3});
    }
  }
  PanicleSegmentationOptions options;
  options.supervoxels.seed_resolution_mm = 4.0;
  const PanicleSegmentation result = SegmentPanicles(srm, ssrm, votes, options);
  const evaluation::Metrics3d m = evaluation::ComparePanicleLabels(result.srm_is_panicle, truth);
  EXPECT_GT(m.iou, 0.9) << "tp " << m.tp << " fp " << m.fp << " fn " << m.fn;
  EXPECT_GT(result.internal_supervoxels, 0u)
      << result.supervoxels << " supervoxels, " << result.coarse_supervoxels << " coarse, iou " << m.iou;
  // PM is within the SRM, and SPM is exactly PM intersected with the SSRM.
  for (std::uint64_t v : result.pm_indices) {
    EXPECT_TRUE(std::binary_search(srm.indices.begin(), srm.indices.end(), v));
  }
  std::vector<std::uint64_t> expected_spm;
  std::set_intersection(result.pm_indices.begin(), result.pm_indices.end(), ssrm.indices.begin(), ssrm.indices.end(),
                        std::back_inserter(expected_spm));
  ASSERT_EQ(result.spm_ssrm_rows.size(), expected_spm.size());
  for (std::size_t k = 0; k < expected_spm.size(); ++k) {
    EXPECT_EQ(ssrm.indices[result.spm_ssrm_rows[k]], expected_spm[k]);
  }
}

}  // namespace
}  // namespace panicle3d::segmentation3d
