// Panicle instances and traits on synthetic voxel plants whose answer is known by
// construction: culms and panicles as capsules of voxels on a 1 mm grid.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "panicle3d/core/error.h"
#include "panicle3d/segmentation3d/voxel_neighbours.h"
#include "panicle3d/traits/convex_hull.h"
#include "panicle3d/traits/panicle_instances.h"
#include "panicle3d/traits/panicle_table.h"
#include "panicle3d/traits/panicle_traits.h"
#include "panicle3d/traits/voxel_geodesic.h"
#include "test_support.h"

namespace panicle3d::traits {
namespace {

using Eigen::Vector3d;

VoxelGrid SmallGrid() {
  VoxelGrid grid;
  grid.origin_mm = {-100, -100, 0};
  grid.dims = {200, 200, 260};
  grid.voxel_mm = 1.0;
  return grid;
}

// A voxel plant built organ by organ; a voxel in two organs keeps the first one's label.
class VoxelPlant {
 public:
  // Voxels whose centres lie within `radius` of the segment a-b.
  void AddCapsule(const Vector3d& a, const Vector3d& b, double radius, std::uint8_t panicle) {
    const Vector3d lo = a.cwiseMin(b).array() - radius, hi = a.cwiseMax(b).array() + radius;
    const Eigen::Vector3i first = grid_.VoxelOf(lo), last = grid_.VoxelOf(hi);
    for (int k = first.z(); k <= last.z(); ++k) {
      for (int j = first.y(); j <= last.y(); ++j) {
        for (int i = first.x(); i <= last.x(); ++i) {
          const Vector3d p = grid_.Centre(i, j, k);
          const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
          if ((p - (a + t * (b - a))).norm() <= radius) labels_.emplace(grid_.Index(i, j, k), panicle);
        }
      }
    }
  }
  carving::Occupancy Srm() const {
    carving::Occupancy o{grid_, {}};
    for (const auto& [index, label] : labels_) o.indices.push_back(index);
    return o;
  }
  std::vector<std::uint8_t> IsPanicle() const {
    std::vector<std::uint8_t> flags;
    for (const auto& [index, label] : labels_) flags.push_back(label);
    return flags;
  }
  const VoxelGrid& grid() const { return grid_; }

 private:
  VoxelGrid grid_ = SmallGrid();
  std::map<std::uint64_t, std::uint8_t> labels_;  // ascending grid index
};

double DistanceToSegment(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return (p - (a + t * (b - a))).norm();
}

TEST(VoxelGeodesic, ChamferStepsAlongFacesEdgesAndCorners) {
  const VoxelGrid grid = SmallGrid();
  carving::Occupancy line{grid, {}};
  for (int i = 0; i < 5; ++i) line.indices.push_back(grid.Index(10 + i, 10, 10));
  line.indices.push_back(grid.Index(15, 11, 10));  // an edge step beyond the end
  line.indices.push_back(grid.Index(16, 12, 11));  // then a corner step
  std::sort(line.indices.begin(), line.indices.end());
  const segmentation3d::VoxelNeighbours rows = segmentation3d::Neighbours26(line);
  VoxelGeodesic geodesic(grid, line.indices, rows);
  geodesic.Grow({0}, 0);
  const std::vector<std::uint32_t>& d = geodesic.distance();
  EXPECT_EQ((std::vector<std::uint32_t>{d[0], d[1], d[2], d[3], d[4]}),
            (std::vector<std::uint32_t>{0, 10, 20, 30, 40}));
  EXPECT_EQ(d[5], 54u);
  EXPECT_EQ(d[6], 71u);
  // A region stops the walk: only voxels with region 1 are entered.
  VoxelGeodesic fenced(grid, line.indices, rows);
  fenced.Grow({0}, 0, {1, 1, 0, 1, 1, 1, 1}, 1);
  EXPECT_EQ(fenced.distance()[1], 10u);
  EXPECT_EQ(fenced.distance()[3], kUnreached);
}

TEST(ConvexHull, VolumeOfACubeAndNoneForAPlane) {
  std::vector<Eigen::Vector3f> cube, plane;
  for (int i = 0; i <= 10; ++i) {
    for (int j = 0; j <= 10; ++j) {
      plane.emplace_back(float(i), float(j), 5.0f);
      for (int k = 0; k <= 10; ++k) cube.emplace_back(float(i), float(j), float(k));
    }
  }
  EXPECT_NEAR(ConvexHullVolume(cube), 1000.0, 1e-6);
  EXPECT_EQ(ConvexHullVolume(plane), 0.0);
  EXPECT_EQ(ConvexHullVolume({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}), 0.0);
}

// Two culms whose panicles lean across each other and cross, a leaf from one culm
// brushing the other panicle, and a small floating piece of PM by one tip.
struct CrossingPanicles {
  VoxelPlant plant;
  Vector3d neck_a{-15, 0, 80}, tip_a{12, 0, 160}, neck_b{15, 0, 80}, tip_b{-12, 4, 160};
  CrossingPanicles() {
    // A rachis continues its culm.
    plant.AddCapsule(neck_a - 80 * (tip_a - neck_a).normalized(), neck_a, 2.0, 0);
    plant.AddCapsule(neck_b - 80 * (tip_b - neck_b).normalized(), neck_b, 2.0, 0);
    plant.AddCapsule(neck_a, tip_a, 3.0, 1);
    plant.AddCapsule(neck_b, tip_b, 3.0, 1);
    for (int w = -6; w <= 6; ++w) plant.AddCapsule({-30, double(w), 40}, {4.0, double(w), 118}, 0.5, 0);  // a leaf
    plant.AddCapsule({-16, 4, 166}, {-15, 4, 167}, 1.2, 1);  // floating PM by b's tip
  }
};

TEST(PanicleInstances, NecksSeedCrossingPanicles) {
  const CrossingPanicles c;
  const carving::Occupancy srm = c.plant.Srm();
  const std::vector<std::uint8_t> pm = c.plant.IsPanicle();
  const PanicleInstances instances = SeparatePanicles(srm, pm);
  ASSERT_EQ(instances.count, 2u);
  EXPECT_EQ(instances.seeded, 2u);
  // Ids follow the necks' lowest voxel: both at z = 80, a (x = -15) first.
  EXPECT_LT((instances.neck_mm[0] - c.neck_a).norm(), 3.0);
  EXPECT_LT((instances.neck_mm[1] - c.neck_b).norm(), 3.0);
  std::size_t clear = 0, right = 0;
  for (std::size_t i = 0; i < srm.indices.size(); ++i) {
    EXPECT_EQ(instances.srm_panicle[i] != 0, pm[i] != 0) << "every PM voxel, and only PM, has a panicle";
    if (!pm[i]) continue;
    const Eigen::Vector3i v = srm.grid.Coordinates(srm.indices[i]);
    const Vector3d p = srm.grid.Centre(v.x(), v.y(), v.z());
    const double to_a = DistanceToSegment(p, c.neck_a, c.tip_a), to_b = DistanceToSegment(p, c.neck_b, c.tip_b);
    if (std::abs(to_a - to_b) < 4.0 || p.z() > 162) continue;  // the crossing and the floating piece
    ++clear;
    right += instances.srm_panicle[i] == (to_a < to_b ? 1u : 2u);
  }
  EXPECT_GE(double(right), 0.95 * double(clear)) << right << " of " << clear;
}

TEST(PanicleInstances, PlantWithoutPanicleHasNone) {
  VoxelPlant plant;
  plant.AddCapsule({0, 0, 0}, {0, 0, 100}, 2.0, 0);
  const PanicleInstances instances = SeparatePanicles(plant.Srm(), plant.IsPanicle());
  EXPECT_EQ(instances.count, 0u);
  const std::vector<PanicleTraits> traits = MeasurePanicles(plant.Srm(), instances, {});
  EXPECT_TRUE(traits.empty());
  const PlantPanicleSummary summary = SummarisePanicles(traits);
  EXPECT_EQ(summary.panicle_count, 0u);
  EXPECT_TRUE(std::isnan(summary.mean_length_mm));
  EXPECT_EQ(summary.total_volume_mm3, 0.0);
}

// One culm and a panicle along `axis` from its neck: a rachis of `length` with three
// primary branches leaving it at 45 degrees.
struct OnePanicle {
  VoxelPlant plant;
  Vector3d neck{0, 0, 80};
  Vector3d tip;
  OnePanicle(const Vector3d& axis, double length) : tip(neck + length * axis.normalized()) {
    plant.AddCapsule({0, 0, 0}, neck, 2.0, 0);  // upright: the panicle bends at its neck
    plant.AddCapsule(neck, tip, 2.0, 1);
    const Vector3d side = axis.unitOrthogonal();
    for (int b = 0; b < 3; ++b) {
      const Vector3d at = neck + (0.25 + 0.2 * b) * (tip - neck);
      const Vector3d out = Eigen::AngleAxisd(2.1 * b, axis.normalized()) * side;
      plant.AddCapsule(at, at + 30.0 * (axis.normalized() + out).normalized(), 1.5, 1);
    }
  }
};

TEST(PanicleTraits, StraightPanicleLengthBranchesDroopAndColour) {
  const OnePanicle one(Vector3d::UnitZ(), 100.0);
  const carving::Occupancy srm = one.plant.Srm();
  const PanicleInstances instances = SeparatePanicles(srm, one.plant.IsPanicle());
  ASSERT_EQ(instances.count, 1u);
  // Every PM voxel coloured (100, 200, 50): greenness (400 - 150) / 350.
  std::vector<std::uint64_t> surface;
  for (std::size_t i = 0; i < srm.indices.size(); ++i) {
    if (instances.srm_panicle[i]) surface.push_back(srm.indices[i]);
  }
  const std::vector<std::array<std::uint8_t, 3>> colours(surface.size(), {100, 200, 50});
  const std::vector<PanicleTraits> traits = MeasurePanicles(srm, instances, {&surface, &colours});
  ASSERT_EQ(traits.size(), 1u);
  const PanicleTraits& t = traits[0];
  EXPECT_EQ(t.voxels, surface.size());
  EXPECT_DOUBLE_EQ(t.volume_mm3, double(surface.size()));
  EXPECT_LT((t.base_mm - one.neck).norm(), 3.0);
  EXPECT_LT((t.tip_mm - one.tip).norm(), 4.0);
  EXPECT_NEAR(t.length_mm, 100.0, 5.0);  // within 5 %
  EXPECT_LT(t.droop_deg, 4.0);
  EXPECT_EQ(t.primary_branches, 3);
  EXPECT_NEAR(t.rgb.x(), 100.0, 1e-9);
  EXPECT_NEAR(t.greenness, 250.0 / 350.0, 1e-9);
  EXPECT_EQ(t.surface_voxels, surface.size());
  EXPECT_GT(t.convex_hull_mm3, double(t.voxels)) << "the hull spans the branches";
  EXPECT_EQ(t.rachis_mm.front(), t.base_mm);
  EXPECT_EQ(t.rachis_mm.back(), t.tip_mm);
}

TEST(PanicleTraits, LeaningPanicleDroopsByItsLean) {
  const Vector3d axis(std::sin(60 * M_PI / 180), 0, std::cos(60 * M_PI / 180));
  const OnePanicle one(axis, 90.0);
  const carving::Occupancy srm = one.plant.Srm();
  const PanicleInstances instances = SeparatePanicles(srm, one.plant.IsPanicle());
  ASSERT_EQ(instances.count, 1u);
  const std::vector<PanicleTraits> traits = MeasurePanicles(srm, instances, {});
  ASSERT_EQ(traits.size(), 1u);
  EXPECT_NEAR(traits[0].droop_deg, 60.0, 5.0);
  EXPECT_NEAR(traits[0].length_mm, 90.0, 4.5);
  EXPECT_TRUE(std::isnan(traits[0].greenness)) << "no surface voxels, no colour";
}

TEST(PanicleTable, RoundTripAndHeaderOnlyForNoPanicle) {
  testing::ScratchDir scratch;
  PanicleTraits t;
  t.panicle = 1;
  t.voxels = 1234;
  t.volume_mm3 = 1234;
  t.length_mm = 181.25;
  t.base_mm = {1.5, -2.25, 600};
  t.tip_mm = {30, 40, 780.5};
  t.primary_branches = 11;
  t.convex_hull_mm3 = 55000.5;
  t.droop_deg = 12.5;
  t.rgb = {120.5, 180, 60};
  t.greenness = 0.3333;
  PanicleTraits uncoloured = t;
  uncoloured.panicle = 2;
  uncoloured.rgb = Vector3d::Constant(std::nan(""));
  uncoloured.greenness = std::nan("");
  WritePanicleTable(scratch / "p.csv", {t, uncoloured});
  const std::vector<PanicleTraits> back = ReadPanicleTable(scratch / "p.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].panicle, 1u);
  EXPECT_EQ(back[0].voxels, 1234u);
  EXPECT_DOUBLE_EQ(back[0].length_mm, 181.25);
  EXPECT_DOUBLE_EQ(back[0].base_mm.y(), -2.25);
  EXPECT_EQ(back[0].primary_branches, 11);
  EXPECT_DOUBLE_EQ(back[0].rgb.x(), 120.5);
  EXPECT_TRUE(std::isnan(back[1].greenness));
  EXPECT_TRUE(std::isnan(back[1].rgb.z()));

  WritePanicleTable(scratch / "none.csv", {});
  EXPECT_EQ(testing::Slurp(scratch / "none.csv"), PanicleHeader(false));
  EXPECT_TRUE(ReadPanicleTable(scratch / "none.csv").empty());
}

TEST(PanicleTable, MalformedTablesNameTheFile) {
  testing::ScratchDir scratch;
  auto message = [&](const std::string& text) {
    testing::WriteText(scratch / "bad.csv", text);
    try {
      ReadPanicleTable(scratch / "bad.csv");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("plant,panicle\n").find("bad.csv: the header"), std::string::npos);
  const std::string header = PanicleHeader(false);
  EXPECT_NE(message(header + "1,2,3\n").find("bad.csv:2: 3 fields"), std::string::npos);
  EXPECT_NE(message(header + "1,10,10.0,x,0,0,0,0,0,0,1,1,1,1,1,1,0\n").find("length_mm holds 'x'"), std::string::npos);
  EXPECT_NE(message(header + "0,10,10.0,1,0,0,0,0,0,0,1,1,1,1,1,1,0\n").find("panicle '0' is not a positive integer"),
            std::string::npos);
  EXPECT_NE(message(header + "1,,10.0,1,0,0,0,0,0,0,1,1,1,1,1,1,0\n").find("voxels '' is not a non-negative"),
            std::string::npos);
  EXPECT_NE(message(header + "1,10,10.0,1,0,0,0,0,0,0,2.5,1,1,1,1,1,0\n").find("primary_branches '2.5'"),
            std::string::npos);
  EXPECT_THROW(ReadPanicleTable(scratch / "missing.csv"), InputError);
}

}  // namespace
}  // namespace panicle3d::traits
