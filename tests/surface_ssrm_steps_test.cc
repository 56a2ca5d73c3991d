// The steps of ColourSurface one by one: surface candidates against a brute-force
// neighbour scan, the slab test and the distortion Jacobian bound against analytic
// values, footprints against every pixel ray of the view, and the depth buffer's
// bookkeeping (ranks, first hits, colour means).
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "panicle3d/carving/occupancy.h"
#include "panicle3d/simulation/simulated_rig.h"
#include "panicle3d/surface/ssrm_steps.h"

namespace panicle3d::surface {
namespace {

using carving::CarvingView;
using carving::Occupancy;

constexpr double kInf = std::numeric_limits<double>::infinity();

// About half of a small grid occupied at random, in blobs so that some voxels are inside.
Occupancy BlobOccupancy(std::mt19937* rng, const VoxelGrid& g) {
  std::uniform_int_distribution<int> centre(0, g.dims.x() - 1), radius(1, 3);
  std::vector<std::pair<Eigen::Vector3i, int>> balls;
  for (int n = 0; n < 8; ++n) balls.push_back({{centre(*rng), centre(*rng), centre(*rng)}, radius(*rng)});
  Occupancy occ;
  occ.grid = g;
  for (int k = 0; k < g.dims.z(); ++k)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int i = 0; i < g.dims.x(); ++i) {
        bool in = false;
        for (const auto& [c, r] : balls) in = in || (Eigen::Vector3i(i, j, k) - c).squaredNorm() <= r * r;
        if (in) occ.indices.push_back(g.Index(i, j, k));
      }
  return occ;
}

// A wide-angle camera with strong barrel and tangential distortion.
simulation::SimulatedRigOptions StrongDistortionRig() {
  simulation::SimulatedRigOptions o;
  o.width = 240;
  o.height = 160;
  o.focal_mm = 12;
  o.k1 = -0.18;
  o.k2 = 0.03;
  o.p1 = 0.004;
  o.p2 = -0.003;
  o.camera_distance_mm = 190;
  o.camera_height_mm = 200;
  o.target_height_mm = 60;
  return o;
}

TEST(SurfaceSsrmSteps, CandidatesAreTheOccupiedVoxelsWithAnEmptyFaceNeighbour) {
  std::mt19937 rng(3);
  VoxelGrid g;
  g.dims = {14, 14, 14};
  g.voxel_mm = 2;
  const Occupancy occ = BlobOccupancy(&rng, g);
  const std::set<std::uint64_t> occupied(occ.indices.begin(), occ.indices.end());
  const auto is_occupied = [&](Eigen::Vector3i v) {
    return g.Contains(v) && occupied.count(g.Index(v.x(), v.y(), v.z())) > 0;
  };
  const SurfaceCandidates candidates = FindSurfaceCandidates(occ);
  ASSERT_EQ(candidates.voxels.size(), candidates.indices.size());
  std::size_t next = 0, inside = 0;
  for (const std::uint64_t index : occ.indices) {
    const Eigen::Vector3i v = g.Coordinates(index);
    std::uint8_t expected = 0;
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3i step = Eigen::Vector3i::Unit(a);
      if (!is_occupied(v - step)) expected |= std::uint8_t(1u << (2 * a));
      if (!is_occupied(v + step)) expected |= std::uint8_t(1u << (2 * a + 1));
    }
    if (expected == 0) {
      ++inside;
      continue;
    }
    ASSERT_LT(next, candidates.indices.size());
    EXPECT_EQ(candidates.indices[next], index);
    EXPECT_EQ(candidates.voxels[next].voxel, v);
    EXPECT_EQ(int(candidates.voxels[next].empty_faces), int(expected)) << v.transpose();
    ++next;
  }
  EXPECT_EQ(next, candidates.indices.size());
  EXPECT_GT(inside, 20u);  // the blobs have an inside, which is no candidate
}

TEST(SurfaceSsrmSteps, RayBoxEntryIsTheSlabDistance) {
  const Eigen::Vector3d lo(0, 0, 0), hi(1, 2, 3);
  const auto entry = [&](Eigen::Vector3d origin, Eigen::Vector3d direction) {
    return RayBoxEntry(origin, direction.cwiseInverse(), lo, hi);
  };
  EXPECT_DOUBLE_EQ(entry({-5, 0.5, 0.5}, {1, 0, 0}), 5.0);
  EXPECT_DOUBLE_EQ(entry({-5, 0.5, 0.5}, {2, 0, 0}), 2.5);  // in units of the direction
  EXPECT_DOUBLE_EQ(entry({0.5, 1, 10}, {0, 0, -0.5}), 14.0);
  EXPECT_DOUBLE_EQ(entry({-1, -1, -1}, {1, 1, 1}), 1.0);  // through the corner
  EXPECT_EQ(entry({0.5, 1, 1}, {0, 0, 1}), 0.0);          // from inside
  EXPECT_EQ(entry({-5, 0.5, 0.5}, {-1, 0, 0}), kInf);     // pointing away
  EXPECT_EQ(entry({-5, 2.5, 0.5}, {1, 0, 0}), kInf);      // passing beside
  EXPECT_DOUBLE_EQ(entry({-5, 0, 0.5}, {1, 0, 0}), 5.0);  // along the face y = 0
  EXPECT_EQ(entry({-5, -1e-9, 0.5}, {1, 0, 0}), kInf);    // just outside that face
}

TEST(SurfaceSsrmSteps, JacobianBoundOfNoDistortionIsTheIdentity) {
  Camera c;
  const JacobianBound b = BoundDistortionJacobian(c, {-0.7, 0.4}, {-0.2, 0.9});
  // The identity, with the bound's headroom for its own rounding.
  EXPECT_DOUBLE_EQ(b.xx, 1 + 1e-9);
  EXPECT_EQ(b.xy, 0.0);
  EXPECT_DOUBLE_EQ(b.yy, 1 + 1e-9);
}

TEST(SurfaceSsrmSteps, JacobianBoundHoldsForTheMeanValueTheorem) {
  Camera c;
  c.k1 = -0.18;
  c.k2 = 0.03;
  c.k3 = 0.01;
  c.p1 = 0.004;
  c.p2 = -0.003;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> corner(-1.2, 1.2), unit(0, 1);
  for (int trial = 0; trial < 200; ++trial) {
    double x0 = corner(rng), x1 = corner(rng), y0 = corner(rng), y1 = corner(rng);
    if (x0 > x1) std::swap(x0, x1);
    if (y0 > y1) std::swap(y0, y1);
    const JacobianBound b = BoundDistortionJacobian(c, {x0, x1}, {y0, y1});
    double tight_x = 0, tight_y = 0;  // largest share of the bound a pair uses
    for (int pair = 0; pair < 50; ++pair) {
      const Eigen::Vector2d n(x0 + unit(rng) * (x1 - x0), y0 + unit(rng) * (y1 - y0));
      const Eigen::Vector2d m(x0 + unit(rng) * (x1 - x0), y0 + unit(rng) * (y1 - y0));
      const Eigen::Vector2d d = c.Distort(n) - c.Distort(m), e = (n - m).cwiseAbs();
      const double bound_x = b.xx * e.x() + b.xy * e.y(), bound_y = b.xy * e.x() + b.yy * e.y();
      ASSERT_LE(std::abs(d.x()), bound_x + 1e-15) << trial;
      ASSERT_LE(std::abs(d.y()), bound_y + 1e-15) << trial;
      tight_x = std::max(tight_x, std::abs(d.x()) / bound_x);
      tight_y = std::max(tight_y, std::abs(d.y()) / bound_y);
    }
    // Not vacuous: within a factor of three of what the map does on the rectangle.
    EXPECT_GT(tight_x, 1.0 / 3) << trial;
    EXPECT_GT(tight_y, 1.0 / 3) << trial;
  }
}

TEST(SurfaceSsrmSteps, RayTableHoldsUnprojectedPixelsAndTheirBounds) {
  const Rig rig = simulation::MakeSimulatedRig(StrongDistortionRig());
  const Camera& c = rig.camera;
  const cv::Rect region(30, 20, 150, 110);
  const RayTable table = MakeRayTable(c, region);
  ASSERT_EQ(table.normalised.size(), std::size_t(region.area()));
  double x0 = kInf, x1 = -kInf, y0 = kInf, y1 = -kInf, du = 0, dv = 0;
  for (int y = 0; y < region.height; ++y)
    for (int x = 0; x < region.width; ++x) {
      const Eigen::Vector2d pixel(x + region.x, y + region.y);
      const Eigen::Vector2d n = table.normalised[std::size_t(y) * region.width + x];
      ASSERT_EQ(n, c.Unproject(pixel).head<2>());
      x0 = std::min(x0, n.x()), x1 = std::max(x1, n.x()), y0 = std::min(y0, n.y()), y1 = std::max(y1, n.y());
      const Eigen::Vector2d back = c.Project({n.x(), n.y(), 1.0});
      du = std::max(du, std::abs(back.x() - pixel.x()));
      dv = std::max(dv, std::abs(back.y() - pixel.y()));
    }
  EXPECT_EQ(table.x0, x0);
  EXPECT_EQ(table.x1, x1);
  EXPECT_EQ(table.y0, y0);
  EXPECT_EQ(table.y1, y1);
  EXPECT_GE(table.residual_u, du);
  EXPECT_GE(table.residual_v, dv);
  EXPECT_LT(table.residual_u, 1e-6);  // Undistort converged
  const JacobianBound b = BoundDistortionJacobian(c, {x0, x1}, {y0, y1});
  EXPECT_EQ(table.jacobian.xx, b.xx);
  EXPECT_EQ(table.jacobian.xy, b.xy);
  EXPECT_EQ(table.jacobian.yy, b.yy);
}

TEST(SurfaceSsrmSteps, FootprintHoldsEveryPixelWhoseRayMeetsTheVoxel) {
  const Rig rig = simulation::MakeSimulatedRig(StrongDistortionRig());
  const cv::Mat mask(rig.camera.height, rig.camera.width, CV_8UC1, cv::Scalar(1));
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> xy(-80, 80), z(0, 160), angle(0, 360);
  int voxels_seen = 0, straddling = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const CarvingView view("v", rig.camera, rig.CameraFromPlant(angle(rng)), mask);
    const double voxel_mm = trial % 2 ? 4.0 : 9.0;
    const ViewGeometry geometry = MakeViewGeometry(view, voxel_mm);
    const RayTable rays = MakeRayTable(rig.camera, view.box());
    const Eigen::Vector3d centre(xy(rng), xy(rng), z(rng));
    const Eigen::Vector3d lo = centre.array() - 0.5 * voxel_mm, hi = centre.array() + 0.5 * voxel_mm;
    Footprint f{0, -1, 0, -1};
    const bool any = VoxelFootprint(geometry, rays, rig.camera, view.ToCamera(centre), &f);
    int hits = 0;
    for (int v = 0; v < view.box().height; ++v)
      for (int u = 0; u < view.box().width; ++u) {
        const Eigen::Vector2d& n = rays.normalised[std::size_t(v) * view.box().width + u];
        const Eigen::Vector3d inverse = (geometry.plant_from_camera * Eigen::Vector3d(n.x(), n.y(), 1)).cwiseInverse();
        if (!std::isfinite(RayBoxEntry(geometry.centre, inverse, lo, hi))) continue;
        ++hits;
        ASSERT_TRUE(any) << "trial " << trial << ": pixel " << u << "," << v << " sees the voxel";
        ASSERT_TRUE(u >= f.u0 && u <= f.u1 && v >= f.v0 && v <= f.v1)
            << "trial " << trial << ": pixel " << u << "," << v << " outside " << f.u0 << ".." << f.u1 << " x " << f.v0
            << ".." << f.v1;
      }
    if (hits == 0) continue;
    ++voxels_seen;
    const bool whole_box = f.u0 == 0 && f.v0 == 0 && f.u1 == view.box().width - 1 && f.v1 == view.box().height - 1;
    straddling += whole_box;
    // Not the whole image: a few pixels around the rays that do meet the voxel.
    if (!whole_box) {
      EXPECT_LE((f.u1 - f.u0 + 1) * (f.v1 - f.v0 + 1), 4 * hits + 200) << "trial " << trial;
    }
  }
  EXPECT_GT(voxels_seen, 60);
  EXPECT_LT(straddling, voxels_seen / 4);
}

TEST(SurfaceSsrmSteps, OnlyFacesWithAnEmptyNeighbourTowardTheCameraFaceIt) {
  const Eigen::Vector3d lo(0, 0, 0), hi(1, 1, 1);
  const std::uint8_t minus_x = 1, plus_x = 2, plus_z = 32;
  EXPECT_TRUE(FacesCamera(minus_x, lo, hi, {-3, 0.5, 0.5}));
  EXPECT_FALSE(FacesCamera(plus_x, lo, hi, {-3, 0.5, 0.5}));  // the empty side looks away
  EXPECT_TRUE(FacesCamera(plus_x, lo, hi, {4, 9, -9}));       // seen obliquely
  EXPECT_FALSE(FacesCamera(minus_x, lo, hi, {0, 0.5, 0.5}));  // in the face's plane
  EXPECT_TRUE(FacesCamera(minus_x | plus_z, lo, hi, {0.5, 0.5, 2}));
  EXPECT_FALSE(FacesCamera(0, lo, hi, {-3, -3, -3}));  // an inner voxel
}

TEST(SurfaceSsrmSteps, DepthBufferIsIndexedLikeTheColoursAndGivesHitsInRasterOrder) {
  simulation::SimulatedRigOptions o;
  o.width = 150;  // boxes wider than 64 pixels: more than one word per row
  o.height = 100;
  const Rig rig = simulation::MakeSimulatedRig(o);
  cv::Mat mask(o.height, o.width, CV_8UC1, cv::Scalar(0));
  cv::RNG random(5);
  random.fill(mask(cv::Rect(7, 11, 131, 70)), cv::RNG::UNIFORM, 0, 2);
  const CarvingView view("v", rig.camera, rig.CameraFromPlant(0), mask);
  const ViewGeometry geometry = MakeViewGeometry(view, 2.0);
  const RayTable rays = MakeRayTable(rig.camera, view.box());
  SilhouetteRays silhouette;
  const std::uint32_t pixels = LoadSilhouetteRays(view, geometry, rays, &silhouette);
  ASSERT_EQ(pixels, view.foreground_pixels());
  ASSERT_EQ(silhouette.depth.size(), pixels);
  ASSERT_EQ(silhouette.words, (view.box().width + 63) / 64);
  // Every third pixel hits candidate k % 5.
  std::vector<FirstHit> expected;
  const std::vector<std::uint64_t> candidate_indices{100, 101, 102, 103, 104};
  std::uint32_t k = 0;
  for (int v = 0; v < o.height; ++v)
    for (int u = 0; u < o.width; ++u) {
      if (!mask.at<std::uint8_t>(v, u)) continue;
      PixelRay& ray = silhouette.depth[k];
      EXPECT_EQ(ray.slot, -1);
      EXPECT_EQ(ray.t, kInf);
      const Eigen::Vector3d direction = geometry.plant_from_camera * rig.camera.Unproject({double(u), double(v)});
      EXPECT_EQ(ray.inverse_direction, direction.cwiseInverse());
      if (k % 3 == 0) {
        ray.slot = std::int32_t(k % 5);
        expected.push_back({std::uint32_t(v * o.width + u), candidate_indices[k % 5]});
      }
      ++k;
    }
  const std::vector<FirstHit> hits = FirstHitsOfView(silhouette, view.box(), o.width, candidate_indices);
  ASSERT_EQ(hits.size(), expected.size());
  for (std::size_t h = 0; h < hits.size(); ++h) {
    EXPECT_EQ(hits[h].pixel, expected[h].pixel) << h;
    EXPECT_EQ(hits[h].voxel, expected[h].voxel) << h;
  }
}

TEST(SurfaceSsrmSteps, TallyCountsViewsOnceAndMeansRoundToNearest) {
  const auto ray = [](std::int32_t slot) { return PixelRay{Eigen::Vector3d::Ones(), 1.0, slot}; };
  ColourTally tally(3);
  // View 0: candidate 0 gets (10, 0, 255) and (11, 1, 254), candidate 2 nothing.
  TallyFirstHits({ray(0), ray(-1), ray(0)}, {{10, 0, 255}, {99, 99, 99}, {11, 1, 254}}, 0, &tally);
  // View 1: candidate 0 once more, candidate 1 once.
  TallyFirstHits({ray(1), ray(0)}, {{7, 8, 9}, {12, 2, 250}}, 1, &tally);
  EXPECT_EQ(tally.seen, (std::vector<std::uint32_t>{2, 1, 0}));
  EXPECT_EQ(tally.last_view, (std::vector<std::int32_t>{1, 1, -1}));
  EXPECT_EQ(tally.sums, (std::vector<std::uint32_t>{33, 3, 759, 3, 7, 8, 9, 1, 0, 0, 0, 0}));
  SurfaceModel model;
  AppendMeanColours(tally, {40, 41, 42}, &model);
  EXPECT_EQ(model.indices, (std::vector<std::uint64_t>{40, 41}));
  EXPECT_EQ(model.colours, (std::vector<Rgb>{{11, 1, 253}, {7, 8, 9}}));  // 33/3, 3/3, 759/3
  EXPECT_EQ(model.samples, (std::vector<std::uint32_t>{3, 1}));
  EXPECT_EQ(model.views, (std::vector<std::uint16_t>{2, 1}));
  // Halves round up; view counts saturate.
  ColourTally halves(1);
  halves.sums = {3, 5, 1, 2};
  halves.seen = {70000};
  SurfaceModel rounded;
  AppendMeanColours(halves, {7}, &rounded);
  EXPECT_EQ(rounded.colours, (std::vector<Rgb>{{2, 3, 1}}));  // 1.5, 2.5, 0.5
  EXPECT_EQ(rounded.views, (std::vector<std::uint16_t>{65535}));
}

}  // namespace
}  // namespace panicle3d::surface
