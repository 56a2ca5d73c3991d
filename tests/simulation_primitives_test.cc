#include <random>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "panicle3d/core/error.h"
#include "panicle3d/simulation/bvh.h"
#include "panicle3d/simulation/primitives.h"
#include "panicle3d/simulation/truth_voxels.h"

namespace panicle3d::simulation {
namespace {

std::vector<Primitive> RandomScene(int count, std::uint32_t seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> pos(-100, 100), unit(-1, 1), size(0.5, 8);
  std::vector<Primitive> scene;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d a(pos(random), pos(random), pos(random));
    const Eigen::Vector3d d(unit(random), unit(random), unit(random));
    switch (i % 4) {
      case 0: scene.push_back(MakeCapsule(a, a + 10 * d, size(random))); break;
      case 1: {
        const Eigen::Matrix3d axes = Eigen::AngleAxisd(3 * unit(random), d.normalized()).toRotationMatrix().transpose();
        scene.push_back(MakeEllipsoid(a, axes, {size(random), size(random), size(random)}));
        break;
      }
      case 2: {
        Primitive prism;
        if (MakePrism(a, a + 10 * d, a + Eigen::Vector3d(5 * unit(random), 8, 3 * unit(random)), 1.0, &prism)) {
          scene.push_back(prism);
        }
        break;
      }
      case 3: scene.push_back(MakeCapsule(a, a, size(random))); break;  // a ball
    }
    scene.back().object_id = std::uint32_t(scene.size());
  }
  return scene;
}

Ray RandomRay(std::mt19937& random) {
  std::uniform_real_distribution<double> unit(-1, 1);
  const Eigen::Vector3d origin = Eigen::Vector3d(unit(random), unit(random), unit(random)).normalized() * 400.0;
  const Eigen::Vector3d target(60 * unit(random), 60 * unit(random), 60 * unit(random));
  return {origin, (target - origin).normalized()};
}

TEST(Primitives, FirstHitIsOnTheBoundaryOfTheSolid) {
  const std::vector<Primitive> scene = RandomScene(200, 3);
  std::mt19937 random(11);
  int hits = 0;
  for (int r = 0; r < 4000; ++r) {
    const Ray ray = RandomRay(random);
    for (const Primitive& p : scene) {
      Hit hit;
      if (!IntersectPrimitive(p, ray, 0, 1e9, &hit)) continue;
      ++hits;
      const Eigen::Vector3d x = ray.origin + hit.t * ray.direction;
      EXPECT_FALSE(PrimitiveContains(p, x - 1e-6 * ray.direction)) << "entered late";
      // A grazing entry can exit at once; every other one is followed by the inside.
      if (std::abs(hit.normal.dot(ray.direction)) > 1e-3) {
        EXPECT_TRUE(PrimitiveContains(p, x + 1e-6 * ray.direction)) << "not entering";
      }
      EXPECT_NEAR(hit.normal.norm(), 1.0, 1e-9);
      EXPECT_LT(hit.normal.dot(ray.direction), 1e-9) << "normal must face the ray";
    }
  }
  EXPECT_GT(hits, 500);
}

TEST(Primitives, ContainedPointsAreInsideTheBounds) {
  const std::vector<Primitive> scene = RandomScene(120, 5);
  std::mt19937 random(2);
  std::uniform_real_distribution<double> pos(-115, 115);
  int inside = 0;
  for (int i = 0; i < 200000; ++i) {
    const Eigen::Vector3d x(pos(random), pos(random), pos(random));
    for (const Primitive& p : scene) {
      if (!PrimitiveContains(p, x)) continue;
      ++inside;
      const Bounds b = PrimitiveBounds(p);
      EXPECT_TRUE((x.array() >= b.min.array() - 1e-9).all() && (x.array() <= b.max.array() + 1e-9).all());
    }
  }
  EXPECT_GT(inside, 100);
}

TEST(Primitives, AnalyticDistances) {
  const Ray ray{{-100, 0, 0}, {1, 0, 0}};
  Hit hit;
  ASSERT_TRUE(IntersectPrimitive(MakeCapsule({0, -50, 0}, {0, 50, 0}, 5), ray, 0, 1e9, &hit));
  EXPECT_NEAR(hit.t, 95.0, 1e-9);
  ASSERT_TRUE(IntersectPrimitive(MakeCapsule({20, 0, 0}, {40, 0, 0}, 5), ray, 0, 1e9, &hit));
  EXPECT_NEAR(hit.t, 115.0, 1e-9);  // through the end ball
  ASSERT_TRUE(IntersectPrimitive(MakeEllipsoid({0, 0, 0}, Eigen::Matrix3d::Identity(), {4, 2, 1}), ray, 0, 1e9, &hit));
  EXPECT_NEAR(hit.t, 96.0, 1e-9);
  Primitive prism;
  ASSERT_TRUE(MakePrism({0, -10, -10}, {0, 10, -10}, {0, 0, 10}, 2.0, &prism));
  ASSERT_TRUE(IntersectPrimitive(prism, ray, 0, 1e9, &hit));
  EXPECT_NEAR(hit.t, 99.0, 1e-9);
  EXPECT_NEAR(hit.normal.x(), -1.0, 1e-12);
  const Ray down{{50, 0, 500}, {0, 0, -1}};
  ASSERT_TRUE(IntersectPrimitive(MakeCylinder(110, 0, 160), down, 0, 1e9, &hit));
  EXPECT_NEAR(hit.t, 340.0, 1e-9);
  EXPECT_TRUE(hit.top_cap);
  EXPECT_FALSE(IntersectPrimitive(MakeCapsule({0, -50, 0}, {0, 50, 0}, 5), ray, 0, 90.0, &hit)) << "t_max ignored";
}

TEST(Bvh, ClosestHitEqualsBruteForce) {
  const std::vector<Primitive> scene = RandomScene(3000, 9);
  const Bvh bvh(scene);
  std::mt19937 random(4);
  int hits = 0;
  for (int r = 0; r < 3000; ++r) {
    const Ray ray = RandomRay(random);
    double best = 1e9;
    int best_index = -1;
    for (std::size_t i = 0; i < scene.size(); ++i) {
      Hit hit;
      if (IntersectPrimitive(scene[i], ray, 0, best, &hit)) {
        best = hit.t;
        best_index = int(i);
      }
    }
    Hit hit;
    std::uint32_t index = 0;
    const bool found = bvh.ClosestHit(ray, 1e9, &hit, &index);
    ASSERT_EQ(found, best_index >= 0);
    if (found) {
      ++hits;
      EXPECT_NEAR(hit.t, best, 1e-9);
    }
  }
  EXPECT_GT(hits, 1000);
}

// Three balls on a 1 mm grid: a leaf ball overlapping panicle 2's ball, which overlaps
// panicle 1's. A voxel is panicle when any panicle organ holds its centre, and belongs to
// the lowest panicle id among them; leaf-only voxels have id 0.
TEST(TruthVoxels, PanicleIdsFollowTheirOrgansAndOverlapsTakeTheLowestId) {
  VoxelGrid grid;
  grid.origin_mm = {-20, -20, -20};
  grid.dims = {40, 40, 40};
  grid.voxel_mm = 1.0;
  auto ball = [](double x, SurfaceLabel label, std::uint16_t panicle) {
    Primitive p = MakeCapsule({x, 0.25, 0.25}, {x, 0.25, 0.25}, 4.0);
    p.label = label;
    p.panicle = panicle;
    return p;
  };
  const TruthVoxels truth = VoxelizePlant({ball(-5, SurfaceLabel::kPlant, 0), ball(0, SurfaceLabel::kPanicle, 2),
                                           ball(5, SurfaceLabel::kPanicle, 1)},
                                          grid);
  ASSERT_EQ(truth.panicle.size(), truth.indices.size());
  std::size_t checked = 0;
  for (std::size_t i = 0; i < truth.indices.size(); ++i) {
    const Eigen::Vector3i v = grid.Coordinates(truth.indices[i]);
    const Eigen::Vector3d c = grid.Centre(v.x(), v.y(), v.z());
    auto inside = [&](double x) { return (c - Eigen::Vector3d(x, 0.25, 0.25)).norm() <= 4.0; };
    const std::uint16_t expected = inside(5) ? 1 : inside(0) ? 2 : 0;
    ASSERT_EQ(truth.panicle[i], expected) << c.transpose();
    ASSERT_EQ(truth.is_panicle[i], expected > 0 ? 1 : 0) << c.transpose();
    checked += inside(-5) && inside(0);  // leaf and panicle 2 share it
  }
  EXPECT_GT(checked, 0u);
  const std::vector<std::size_t> per_panicle = truth.VoxelsPerPanicle(2);
  ASSERT_EQ(per_panicle.size(), 3u);
  EXPECT_EQ(per_panicle[0] + per_panicle[1] + per_panicle[2], truth.indices.size());
  EXPECT_EQ(per_panicle[1] + per_panicle[2], truth.PanicleCount());
  EXPECT_GT(per_panicle[1], per_panicle[2]);  // panicle 2 lost its overlap with panicle 1
  EXPECT_THROW(truth.VoxelsPerPanicle(1), InternalError);
}

}  // namespace
}  // namespace panicle3d::simulation
