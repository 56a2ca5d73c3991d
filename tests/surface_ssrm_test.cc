// Surface colouring: depth-buffer splatting against ray marching (3D DDA), colour means,
// first-hit callbacks and the decode-reduction rule.
#include <random>

#include <gtest/gtest.h>

#include "panicle3d/carving/sfs.h"
#include "panicle3d/core/error.h"
#include "panicle3d/simulation/simulated_rig.h"
#include "panicle3d/surface/ssrm.h"

namespace panicle3d::surface {
namespace {

using carving::CarvingView;
using carving::Occupancy;

// Random solid: union of voxelised balls and boxes on a small grid.
Occupancy RandomOccupancy(std::mt19937* rng, const VoxelGrid& g) {
  std::uniform_int_distribution<int> c(6, g.dims.x() - 7), r(2, 6);
  std::vector<std::pair<Eigen::Vector3i, int>> balls;
  for (int n = 0; n < 6; ++n) balls.push_back({{c(*rng), c(*rng), c(*rng)}, r(*rng)});
  Occupancy occ;
  occ.grid = g;
  for (int k = 0; k < g.dims.z(); ++k)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int i = 0; i < g.dims.x(); ++i) {
        bool in = false;
        for (const auto& [centre, radius] : balls)
          in = in || (Eigen::Vector3i(i, j, k) - centre).squaredNorm() <= radius * radius;
        // A slab with holes makes concavities and occluders.
        in = in || (k == 10 && (i + j) % 5 != 0);
        if (in) occ.indices.push_back(g.Index(i, j, k));
      }
  return occ;
}

struct Scene {
  std::vector<CarvingView> views;
  std::vector<std::vector<Rgb>> colours;
};

Scene RandomViews(std::mt19937* rng, int n, int width, double tilt_height_mm) {
  simulation::SimulatedRigOptions o;
  o.width = width;
  o.height = width * 2 / 3;
  o.camera_height_mm = tilt_height_mm;
  const Rig rig = simulation::MakeSimulatedRig(o);
  Scene scene;
  cv::RNG random((*rng)());
  for (int v = 0; v < n; ++v) {
    cv::Mat mask(rig.camera.height, rig.camera.width, CV_8UC1);
    random.fill(mask, cv::RNG::UNIFORM, 0, 4);
    mask = mask != 0;  // 3/4 of the pixels are "silhouette"
    cv::Mat bgr(rig.camera.height, rig.camera.width, CV_8UC3);
    random.fill(bgr, cv::RNG::UNIFORM, 0, 256);
    scene.views.emplace_back("view_" + std::to_string(v), rig.camera, rig.CameraFromPlant(360.0 * v / n + 7), mask);
    scene.colours.push_back(SilhouetteColours(scene.views.back(), bgr));
  }
  return scene;
}

TEST(SurfaceSsrm, SplattingEqualsRayMarching) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 3; ++trial) {
    VoxelGrid g;
    g.dims = {48, 48, 48};
    g.voxel_mm = 8 - trial * 2;  // 8, 6, 4 mm: 3 to 1.5 px per voxel
    g.origin_mm = {-24 * g.voxel_mm, -24 * g.voxel_mm, 300};
    const Occupancy occ = RandomOccupancy(&rng, g);
    const Scene scene = RandomViews(&rng, 5, 320, trial == 2 ? 1200 : 600);
    std::vector<std::uint64_t> callback_hits(scene.views.size(), 0);
    const SurfaceModel fast =
        ColourSurface(scene.views, scene.colours, occ,
                      [&](int view, const std::vector<FirstHit>& hits) { callback_hits[view] = hits.size(); });
    const SurfaceModel reference = ColourSurfaceByDda(scene.views, scene.colours, occ);
    ASSERT_GT(reference.indices.size(), 500u);
    EXPECT_EQ(fast.indices, reference.indices) << "trial " << trial;
    EXPECT_EQ(fast.samples, reference.samples) << "trial " << trial;
    EXPECT_EQ(fast.views, reference.views) << "trial " << trial;
    EXPECT_EQ(fast.unexplained_pixels, reference.unexplained_pixels) << "trial " << trial;
    EXPECT_TRUE(fast.colours == reference.colours) << "trial " << trial;
    std::uint64_t samples = 0, hits = 0;
    for (const auto s : fast.samples) samples += s;
    for (const auto h : callback_hits) hits += h;
    EXPECT_EQ(hits, samples);
  }
}

TEST(SurfaceSsrm, SplattingEqualsRayMarchingUnderStrongDistortionAndLargeFootprints) {
  // A wide-angle lens with strong barrel and tangential distortion close to the grid:
  // voxels span 3 to 7 px and their footprints are curved, which a footprint bound that
  // is not conservative would cut.
  std::mt19937 rng(5);
  VoxelGrid g;
  g.dims = {40, 40, 40};
  g.voxel_mm = 4;
  g.origin_mm = {-80, -80, 0};
  const Occupancy occ = RandomOccupancy(&rng, g);
  simulation::SimulatedRigOptions o;
  o.width = 420;
  o.height = 280;
  o.focal_mm = 12;  // image corners 1.5 (undistorted) from the axis in normalised units
  o.k1 = -0.18;
  o.k2 = 0.03;
  o.p1 = 0.004;
  o.p2 = -0.003;
  o.camera_distance_mm = 190;
  o.camera_height_mm = 200;
  o.target_height_mm = 60;
  const Rig rig = simulation::MakeSimulatedRig(o);
  Scene scene;
  for (int v = 0; v < 6; ++v) {
    cv::Mat mask(rig.camera.height, rig.camera.width, CV_8UC1);
    cv::randu(mask, 0, 8);
    mask = mask != 0;
    cv::Mat bgr(rig.camera.height, rig.camera.width, CV_8UC3);
    cv::randu(bgr, 0, 256);
    scene.views.emplace_back("view_" + std::to_string(v), rig.camera, rig.CameraFromPlant(60.0 * v + 20), mask);
    scene.colours.push_back(SilhouetteColours(scene.views.back(), bgr));
  }
  const SurfaceModel fast = ColourSurface(scene.views, scene.colours, occ);
  const SurfaceModel reference = ColourSurfaceByDda(scene.views, scene.colours, occ);
  ASSERT_GT(reference.indices.size(), 500u);
  EXPECT_EQ(fast.indices, reference.indices);
  EXPECT_EQ(fast.samples, reference.samples);
  EXPECT_EQ(fast.views, reference.views);
  EXPECT_EQ(fast.unexplained_pixels, reference.unexplained_pixels);
  EXPECT_TRUE(fast.colours == reference.colours);
}

TEST(SurfaceSsrm, VoxelsStraddlingTheCameraPlaneAreHandled) {
  // The camera sits just outside the grid, so some voxels lie partly behind it; they
  // project nowhere sensible and must neither crash nor hide what DDA sees.
  std::mt19937 rng(9);
  VoxelGrid g;
  g.dims = {32, 32, 32};
  g.voxel_mm = 6;
  g.origin_mm = {-96, -96, 0};
  Occupancy occ = RandomOccupancy(&rng, g);
  simulation::SimulatedRigOptions o;
  o.width = 240;
  o.height = 160;
  o.focal_mm = 9;
  o.axis_tilt_deg = 0;
  o.camera_distance_mm = 101;
  o.camera_height_mm = 150;
  o.target_height_mm = 0;
  const Rig rig = simulation::MakeSimulatedRig(o);
  // Fill the grid's top corner next to the camera, through the camera plane.
  std::vector<std::uint64_t> extra;
  for (int k = 20; k < 32; ++k)
    for (int j = 12; j < 20; ++j)
      for (int i = 28; i < 32; ++i) extra.push_back(g.Index(i, j, k));
  occ.indices.insert(occ.indices.end(), extra.begin(), extra.end());
  std::sort(occ.indices.begin(), occ.indices.end());
  occ.indices.erase(std::unique(occ.indices.begin(), occ.indices.end()), occ.indices.end());
  const cv::Mat mask(o.height, o.width, CV_8UC1, cv::Scalar(1));
  cv::Mat bgr(o.height, o.width, CV_8UC3);
  cv::randu(bgr, 0, 256);
  std::vector<CarvingView> views{CarvingView("v", rig.camera, rig.CameraFromPlant(0), mask)};
  std::vector<std::vector<Rgb>> colours{SilhouetteColours(views[0], bgr)};
  bool straddles = false;
  for (const std::uint64_t index : extra) {
    const Eigen::Vector3i v = g.Coordinates(index);
    double z0 = 1e9, z1 = -1e9;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner =
          g.origin_mm + (v + Eigen::Vector3i(c & 1, (c >> 1) & 1, (c >> 2) & 1)).cast<double>() * g.voxel_mm;
      const double z = views[0].ToCamera(corner).z();
      z0 = std::min(z0, z);
      z1 = std::max(z1, z);
    }
    straddles = straddles || (z0 < 0 && z1 > 0);
  }
  ASSERT_TRUE(straddles);
  const SurfaceModel fast = ColourSurface(views, colours, occ);
  const SurfaceModel reference = ColourSurfaceByDda(views, colours, occ);
  ASSERT_GT(reference.indices.size(), 50u);
  EXPECT_EQ(fast.indices, reference.indices);
  EXPECT_EQ(fast.samples, reference.samples);
  EXPECT_TRUE(fast.colours == reference.colours);
}

TEST(SurfaceSsrm, FirstHitsAreOnTheCameraSideOfACube) {
  // A solid 20^3 cube seen from one view: every hit voxel has an empty neighbour toward
  // the camera, and the mean colour is the uniform image colour.
  VoxelGrid g;
  g.dims = {20, 20, 20};
  g.voxel_mm = 5;
  g.origin_mm = {-50, -50, 400};
  Occupancy occ;
  occ.grid = g;
  for (std::uint64_t i = 0; i < g.VoxelCount(); ++i) occ.indices.push_back(i);
  simulation::SimulatedRigOptions o;
  o.width = 300;
  o.height = 200;
  const Rig rig = simulation::MakeSimulatedRig(o);
  const cv::Mat mask(200, 300, CV_8UC1, cv::Scalar(255));
  const cv::Mat bgr(200, 300, CV_8UC3, cv::Scalar(10, 120, 200));
  std::vector<CarvingView> views{CarvingView("v", rig.camera, rig.CameraFromPlant(0), mask)};
  std::vector<std::vector<Rgb>> colours{SilhouetteColours(views[0], bgr)};
  const SurfaceModel model = ColourSurface(views, colours, occ);
  ASSERT_GT(model.indices.size(), 100u);
  const Eigen::Vector3d camera = rig.CameraCentreInPlant(0);
  for (std::size_t n = 0; n < model.indices.size(); ++n) {
    const Eigen::Vector3i v = g.Coordinates(model.indices[n]);
    const Eigen::Vector3d c = g.Centre(v.x(), v.y(), v.z());
    // The camera is at +x and above: only the +x face and the top are visible.
    ASSERT_GT(camera.x(), g.origin_mm.x() + 100);
    ASSERT_GT(camera.z(), g.origin_mm.z() + 100);
    EXPECT_TRUE(v.x() == g.dims.x() - 1 || v.z() == g.dims.z() - 1) << v.transpose() << " centre " << c.transpose();
    EXPECT_EQ(model.colours[n], (Rgb{200, 120, 10}));
    EXPECT_EQ(model.views[n], 1);
  }
}

TEST(SurfaceSsrm, DecodeReductionKeepsVoxelsAboveRootTwoPixels) {
  EXPECT_EQ(ChooseDecodeReduction(4843, 1.0, 2400), 1);  // 2.0 px at full size, 1.0 at 1/2
  EXPECT_EQ(ChooseDecodeReduction(4843, 2.0, 2400), 2);  // 4.0 px -> 2.0 px at 1/2
  EXPECT_EQ(ChooseDecodeReduction(4843, 0.5, 2400), 1);  // below the bound even at full size
  EXPECT_EQ(ChooseDecodeReduction(4843, 8.0, 2400), 8);
}

TEST(SurfaceSsrm, RejectsCameraInsideTheGrid) {
  VoxelGrid g;  // default 1 m grid; put the plant frame so the camera is inside it
  simulation::SimulatedRigOptions o;
  o.width = 60;
  o.height = 40;
  o.camera_distance_mm = 300;
  const Rig rig = simulation::MakeSimulatedRig(o);
  Occupancy occ;
  occ.grid = g;
  occ.indices = {g.Index(512, 512, 500)};
  const cv::Mat mask(40, 60, CV_8UC1, cv::Scalar(255));
  std::vector<CarvingView> views{CarvingView("v", rig.camera, rig.CameraFromPlant(0), mask)};
  std::vector<std::vector<Rgb>> colours{SilhouetteColours(views[0], cv::Mat(40, 60, CV_8UC3, cv::Scalar(0, 0, 0)))};
  EXPECT_THROW(ColourSurface(views, colours, occ), InputError);
}

}  // namespace
}  // namespace panicle3d::surface
