// Shape from silhouette: the hierarchical carver against the dense reference on random
// scenes, an analytic sphere, and the reduced-resolution camera.
#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/reduced_camera.h"
#include "panicle3d/carving/sfs.h"
#include "panicle3d/carving/voxel_test.h"
#include "panicle3d/core/error.h"
#include "panicle3d/simulation/simulated_rig.h"

namespace panicle3d::carving {

// How gtest names a failing SIMD test's kernel.
void PrintTo(VoxelTestKernel kernel, std::ostream* os) { *os << VoxelTestKernelName(kernel); }

namespace {

Rig SmallRig(int width, double distortion_scale = 1.0) {
  simulation::SimulatedRigOptions o;
  o.width = width;
  o.height = width * 2 / 3;
  o.k1 *= distortion_scale;
  o.k2 *= distortion_scale;
  o.p1 *= distortion_scale;
  o.p2 *= distortion_scale;
  return simulation::MakeSimulatedRig(o);
}

struct Blob {
  Eigen::Vector3d centre;
  double radius;
};

// Masks of random balls: for every pixel, does its ray meet a ball? Views `views` evenly
// over a turn.
std::vector<CarvingView> BlobViews(const Rig& rig, const std::vector<Blob>& blobs, int views, int block_px) {
  std::vector<CarvingView> out;
  for (int v = 0; v < views; ++v) {
    const double theta = 360.0 * v / views;
    const Eigen::Isometry3d pose = rig.CameraFromPlant(theta);
    const Eigen::Vector3d centre = rig.CameraCentreInPlant(theta);
    const Eigen::Matrix3d plant_from_camera = pose.linear().transpose();
    cv::Mat mask = cv::Mat::zeros(rig.camera.height, rig.camera.width, CV_8UC1);
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x) {
        const Eigen::Vector3d d = (plant_from_camera * rig.camera.Unproject({double(x), double(y)})).normalized();
        for (const Blob& b : blobs) {
          const Eigen::Vector3d oc = b.centre - centre;
          const double along = oc.dot(d);
          if (along > 0 && (oc - along * d).squaredNorm() <= b.radius * b.radius) {
            mask.at<std::uint8_t>(y, x) = 255;
            break;
          }
        }
      }
    out.emplace_back("view_" + std::to_string(v), rig.camera, pose, mask, block_px);
  }
  return out;
}

std::vector<Blob> RandomBlobs(std::mt19937* rng, int count) {
  std::uniform_real_distribution<double> xy(-120, 120), z(250, 650), r(15, 60);
  std::vector<Blob> blobs;
  for (int i = 0; i < count; ++i) blobs.push_back({{xy(*rng), xy(*rng), z(*rng)}, r(*rng)});
  return blobs;
}

VoxelGrid SmallGrid() {
  VoxelGrid g;
  g.origin_mm = {-200, -200, 170};
  g.dims = {64, 64, 64};
  g.voxel_mm = 400.0 / 64;
  return g;
}

TEST(CarvingSfs, HierarchicalEqualsDenseOnRandomScenes) {
  std::mt19937 rng(7);
  int checked = 0;
  for (int scene = 0; scene < 6; ++scene) {
    // Scenes 4 and 5: ten times the simulated rig's lens distortion (padding check).
    const Rig rig = SmallRig(240, scene >= 4 ? 10.0 : 1.0);
    const std::vector<CarvingView> views = BlobViews(rig, RandomBlobs(&rng, 3 + scene), 6 + scene, scene % 2 ? 1 : 4);
    // Leaves of 12 (the default) hold more voxels than a leaf's whole-cell tests stop at,
    // and below a top cell of 48 they take views in their parent's sorted order (the 64
    // voxel grid also leaves top cells of 16, whose leaves are 8).
    const std::vector<int> leaves =
        scene % 3 == 0 ? std::vector<int>{4, 12} : std::vector<int>{scene % 3 == 1 ? 1 : 16};
    for (const int leaf : leaves)
      for (const bool outside_carves : {false, true}) {
        SfsOptions o;
        o.grid = SmallGrid();
        o.outside_image_carves = outside_carves;
        // One scene with the scalar voxel test in the leaves, three with AVX2 (where the CPU
        // has it), the others with the fastest.
        o.voxel_test = scene == 2                                                      ? VoxelTestKernel::kScalar
                       : scene % 2 && VoxelTestKernelAvailable(VoxelTestKernel::kAvx2) ? VoxelTestKernel::kAvx2
                                                                                       : FastestVoxelTestKernel();
        o.top_cell_voxels = scene % 3 == 0 ? 48 : 16;
        o.leaf_cell_voxels = leaf;
        const Occupancy dense = CarveDense(views, o);
        const Occupancy fast = CarveHierarchical(views, o);
        ASSERT_GT(dense.indices.size(), 100u) << "scene " << scene;
        ASSERT_LT(dense.indices.size(), o.grid.VoxelCount() / 4) << "scene " << scene;
        EXPECT_EQ(fast.indices, dense.indices) << "scene " << scene << " leaf " << leaf << " outside_carves "
                                               << outside_carves << " voxel test " << VoxelTestKernelName(o.voxel_test);
        ++checked;
      }
  }
  EXPECT_EQ(checked, 16);
}

TEST(CarvingSfs, HierarchicalEqualsDenseWhenTheGridIsNoMultipleOfTheTopCell) {
  // Partial top cells on every axis: the join of the cells' survivors walks rows that end
  // inside a cell, and slabs and cell rows shorter than a cell. The grid starts inside the
  // blobs' reach, so voxels of the first column survive: a join taking the next row's
  // first voxel into the current row would misorder them.
  std::mt19937 rng(11);
  const Rig rig = SmallRig(240, 1.0);
  const std::vector<CarvingView> views = BlobViews(rig, RandomBlobs(&rng, 5), 7, 4);
  SfsOptions o;
  o.grid = SmallGrid();
  o.grid.origin_mm.x() = o.grid.origin_mm.y() = -150;
  o.grid.dims = {61, 50, 45};
  o.top_cell_voxels = 16;
  o.leaf_cell_voxels = 4;
  const Occupancy dense = CarveDense(views, o);
  ASSERT_GT(dense.indices.size(), 100u);
  ASSERT_TRUE(std::any_of(dense.indices.begin(), dense.indices.end(),
                          [&](std::uint64_t index) { return o.grid.Coordinates(index).x() == 0; }));
  EXPECT_EQ(CarveHierarchical(views, o).indices, dense.indices);
  o.top_cell_voxels = 7;  // remainders of 5, 1 and 3 voxels
  o.leaf_cell_voxels = 3;
  EXPECT_EQ(CarveHierarchical(views, o).indices, dense.indices);
}

TEST(CarvingSfs, OutsideImageOptionDecidesVoxelsNoViewSees) {
  // A grid reaching far beside the plant: voxels outside every image survive by default
  // and are carved with outside_image_carves.
  const Rig rig = SmallRig(120);
  const std::vector<CarvingView> views = BlobViews(rig, {{{0, 0, 450}, 50}}, 4, 4);
  SfsOptions o;
  o.grid.origin_mm = {-3000, -3000, -1500};
  o.grid.dims = {32, 32, 32};
  o.grid.voxel_mm = 6000.0 / 32;
  const Occupancy kept = CarveHierarchical(views, o);
  o.outside_image_carves = true;
  const Occupancy carved = CarveHierarchical(views, o);
  EXPECT_GT(kept.indices.size(), 100u);
  EXPECT_LT(carved.indices.size(), kept.indices.size());
  EXPECT_EQ(kept.indices, CarveDense(views, {o.grid}).indices);
}

TEST(CarvingSfs, SphereCarvesBetweenItsVolumeAndTheConeBound) {
  const double radius = 100;
  const Eigen::Vector3d centre(0, 0, 450);
  const Rig rig = SmallRig(360);
  const int n_views = 12;
  const std::vector<CarvingView> views = BlobViews(rig, {{centre, radius}}, n_views, 4);
  SfsOptions o;
  o.grid.origin_mm = {-150, -150, 300};
  o.grid.dims = {75, 75, 75};
  o.grid.voxel_mm = 4;
  const Occupancy hull = CarveHierarchical(views, o);
  std::vector<bool> kept(o.grid.VoxelCount(), false);
  for (const auto i : hull.indices) kept[i] = true;
  // A voxel whose centre is inside the sphere by more than a pixel's footprint projects
  // into a pixel whose centre ray (within 0.71 px of the projection) meets the sphere,
  // in every view: never carved. Footprint at the far side of the sphere: ~6.6 mm.
  double d_far = 0;
  for (const auto& v : views) d_far = std::max(d_far, (v.ToCamera(centre)).z() + radius);
  const double margin = d_far / rig.camera.fx;
  ASSERT_LT(margin, 0.1 * radius);
  std::uint64_t inside = 0, carved_inside = 0;
  for (int k = 0; k < o.grid.dims.z(); ++k)
    for (int j = 0; j < o.grid.dims.y(); ++j)
      for (int i = 0; i < o.grid.dims.x(); ++i) {
        if ((o.grid.Centre(i, j, k) - centre).norm() < radius - margin) {
          ++inside;
          carved_inside += !kept[o.grid.Index(i, j, k)];
        }
      }
  EXPECT_GT(inside, 10000u);
  EXPECT_EQ(carved_inside, 0u);
  // Volume: at least the sphere's (less one voxel layer), at most the intersection of
  // the cones. Cameras circle at distance D (> 1650 mm) near the sphere's height, so each
  // cone has half-angle asin(R/D) and, within the sphere's depth, a radius below
  // rho = (D + R) tan(asin(R/D)); the horizontal section is inside the regular n-gon
  // circumscribing a circle of rho, the vertical extent within +-rho (plus a voxel).
  const double s = o.grid.voxel_mm;
  const double volume = double(hull.indices.size()) * s * s * s;
  const double sphere = 4.0 / 3.0 * M_PI * radius * radius * radius;
  double d_min = 1e300;
  for (const auto& v : views) d_min = std::min(d_min, (-(v.rotation().transpose() * v.translation()) - centre).norm());
  const double alpha = std::asin(radius / d_min);
  const double rho = (d_min + radius) * std::tan(alpha) + s;
  const double ngon = n_views * rho * rho * std::tan(M_PI / n_views);
  const double bound = ngon * 2 * rho;
  EXPECT_GT(volume, 4.0 / 3.0 * M_PI * std::pow(radius - s, 3));
  EXPECT_GT(volume, sphere * 0.95);
  EXPECT_LT(volume, bound);
  EXPECT_LT(volume, sphere * 1.5);  // 12 views: the hull is close to the sphere
}

TEST(CarvingSfs, EmptySilhouettesCarveEverythingInView) {
  const Rig rig = SmallRig(120);
  const Eigen::Isometry3d pose = rig.CameraFromPlant(0);
  const std::vector<CarvingView> views{
      CarvingView("empty", rig.camera, pose, cv::Mat::zeros(rig.camera.height, rig.camera.width, CV_8UC1))};
  SfsOptions o;
  o.grid = SmallGrid();
  EXPECT_EQ(CarveHierarchical(views, o).indices, CarveDense(views, o).indices);
  o.outside_image_carves = true;
  EXPECT_TRUE(CarveHierarchical(views, o).indices.empty());
}

TEST(CarvingSfs, CarvingViewRejectsMaskOfWrongSize) {
  const Rig rig = SmallRig(120);
  EXPECT_THROW(CarvingView("v", rig.camera, rig.CameraFromPlant(0), cv::Mat::zeros(10, 10, CV_8UC1)), InputError);
}

TEST(CarvingSfs, CountInBlocksBoundsTheExactCount) {
  const Rig rig = SmallRig(120);
  std::mt19937 rng(3);
  cv::Mat mask(rig.camera.height, rig.camera.width, CV_8UC1);
  cv::randu(mask, 0, 2);
  mask *= 255;
  const CarvingView exact("v", rig.camera, rig.CameraFromPlant(0), mask, 1);
  const CarvingView blocked("v", rig.camera, rig.CameraFromPlant(0), mask, 4);
  // Blocks are addressed with shifts.
  EXPECT_THROW(CarvingView("v", rig.camera, rig.CameraFromPlant(0), mask, 3), InternalError);
  EXPECT_THROW(CarvingView("v", rig.camera, rig.CameraFromPlant(0), mask, 0), InternalError);
  std::uniform_int_distribution<int> u(0, rig.camera.width - 1), v(0, rig.camera.height - 1);
  for (int trial = 0; trial < 200; ++trial) {
    int u0 = u(rng), u1 = u(rng), v0 = v(rng), v1 = v(rng);
    if (u0 > u1) std::swap(u0, u1);
    if (v0 > v1) std::swap(v0, v1);
    const PixelRect rect{u0, v0, u1, v1};
    std::uint64_t area1 = 0, area4 = 0;
    const std::uint64_t c1 = exact.CountInBlocks(rect, &area1);
    EXPECT_EQ(area1, rect.Area());
    EXPECT_EQ(c1, std::uint64_t(cv::countNonZero(mask(cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1)))));
    const std::uint64_t c4 = blocked.CountInBlocks(rect, &area4);
    EXPECT_GE(c4, c1);
    EXPECT_GE(area4, area1);
    // The enclosing rectangle has at least the holes of the query: "all silhouette" and
    // "no silhouette" verdicts on it hold for the query.
    EXPECT_GE(area4 - c4, area1 - c1);
  }
}

// Both carvers read the silhouette through IsForeground, so the random-scene equality
// cannot catch a wrong bit: compare it with the mask itself, pixel by pixel, with the
// foreground box at odd offsets and sizes (tiles cut by the box edges) and outside it.
TEST(CarvingSfs, IsForegroundIsTheMaskAtEveryPixel) {
  const Rig rig = SmallRig(120);
  std::mt19937 rng(11);
  for (const cv::Rect box : {cv::Rect(3, 5, 37, 29), cv::Rect(0, 0, 120, 80), cv::Rect(119, 79, 1, 1)}) {
    cv::Mat mask = cv::Mat::zeros(rig.camera.height, rig.camera.width, CV_8UC1);
    cv::Mat noise(box.size(), CV_8UC1);
    cv::randu(noise, 0, 2);
    noise.copyTo(mask(box));
    // Corners set, so the bounding box is exactly `box`.
    mask.at<std::uint8_t>(box.y, box.x) = mask.at<std::uint8_t>(box.br().y - 1, box.br().x - 1) = 1;
    mask *= 255;
    const CarvingView view("v", rig.camera, rig.CameraFromPlant(0), mask);
    ASSERT_EQ(view.box(), box);
    int foreground = 0;
    for (int v = -2; v < rig.camera.height + 2; ++v)
      for (int u = -2; u < rig.camera.width + 2; ++u) {
        const bool expected = view.InImage(u, v) && mask.at<std::uint8_t>(v, u) != 0;
        ASSERT_EQ(view.IsForeground(u, v), expected) << "pixel " << u << "," << v;
        foreground += expected;
      }
    EXPECT_EQ(std::uint64_t(foreground), view.foreground_pixels());
  }
}

// The SIMD voxel tests, each where the CPU has it (skipped, and named, where not).
class SimdVoxelTest : public ::testing::TestWithParam<VoxelTestKernel> {
 protected:
  void SetUp() override {
    if (!VoxelTestKernelAvailable(GetParam())) GTEST_SKIP() << "this CPU has no " << VoxelTestKernelName(GetParam());
  }
};
INSTANTIATE_TEST_SUITE_P(CarvingSfs, SimdVoxelTest, ::testing::Values(VoxelTestKernel::kAvx2, VoxelTestKernel::kAvx512),
                         [](const ::testing::TestParamInfo<VoxelTestKernel>& info) {
                           return info.param == VoxelTestKernel::kAvx2 ? "Avx2" : "Avx512";
                         });

// The kernel asked for is the one that ran (a fall-back to the other would pass the rest).
void ExpectKernelRan(const VoxelTestStats& stats, VoxelTestKernel kernel) {
  const bool sixteen = kernel == VoxelTestKernel::kAvx512;
  EXPECT_GT(sixteen ? stats.avx512_lanes : stats.avx2_lanes, 0);
  EXPECT_EQ(sixteen ? stats.avx2_lanes : stats.avx512_lanes, 0);
}

// The hierarchical carver's leaves use a SIMD voxel test; the dense reference and the
// random-scene equality use it only through the carver. Here every lane is checked against
// Survives itself: noise masks (a one-pixel error flips half the answers), a fine grid of
// voxels a fraction of a pixel apart (projections on pixel borders), a grid reaching behind
// the cameras and beyond the images, strong distortion, an empty view, and counts that are
// not a multiple of eight or sixteen. Voxels anywhere in the grid (most lanes are far from
// the anchor and take the exact test) and in 8^3 blocks promised near the first voxel; the
// filter is off for the wide grid's huge voxels (the next tests cover leaf-sized sets where
// the shortcut decides).
TEST_P(SimdVoxelTest, IsTheScalarTest) {
  const VoxelTestKernel kernel = GetParam();
  VoxelTestStats ran;
  std::mt19937 rng(5);
  for (const double distortion : {1.0, 10.0}) {
    Rig rig = SmallRig(150, distortion);
    rig.camera.k3 = -0.02 * distortion;  // the simulated lens has none; exercise the r^6 term
    std::vector<CarvingView> views;
    for (int v = 0; v < 4; ++v) {
      cv::Mat mask = cv::Mat::zeros(rig.camera.height, rig.camera.width, CV_8UC1);
      if (v < 3) {
        const cv::Rect box(7 * v + 3, 5 * v + 1, 120 - 9 * v, 80 - 11 * v);
        cv::Mat noise(box.size(), CV_8UC1);
        cv::randu(noise, 0, 2);
        noise.copyTo(mask(box));
        mask *= 255;
      }
      views.emplace_back("v", rig.camera, rig.CameraFromPlant(90.0 * v + 10), mask);
    }
    VoxelGrid fine;
    fine.origin_mm = {-60, -60, 300};
    fine.dims = {96, 96, 96};
    fine.voxel_mm = 120.0 / 96 / 3;  // about a third of a pixel at the plant
    VoxelGrid wide;
    wide.origin_mm = {-3000, -3000, -1500};
    wide.dims = {64, 64, 64};
    wide.voxel_mm = 6000.0 / 64;
    int lanes_checked = 0, survivors = 0, carved = 0, far_lanes = 0;
    for (const VoxelGrid& grid : {fine, wide}) {
      std::uniform_int_distribution<int> coordinate(0, grid.dims.x() - 1);
      for (const CarvingView& view : views) {
        const GridInView in_view(view, grid);
        for (const bool outside_carves : {false, true}) {
          for (const int n : {1, 2, 3, 4, 5, 7, 17, 64, 509})
            for (const bool leaf : {false, true}) {
              // Scattered over the grid, or a leaf's 8^3 block (then promised near the first
              // voxel, as the carver does). Past n, up to the multiple of 16, coordinates as
              // stale as a leaf's: lanes the kernel must ignore.
              std::uniform_int_distribution<int> corner(0, grid.dims.x() - 8), offset(0, 7);
              const int ci = corner(rng), cj = corner(rng), ck = corner(rng);
              std::vector<std::int32_t> i(n + 15), j(n + 15), k(n + 15);
              for (int a = 0; a < n + 15; ++a) {
                i[a] = leaf ? ci + offset(rng) : coordinate(rng);
                j[a] = leaf ? cj + offset(rng) : coordinate(rng);
                k[a] = leaf ? ck + offset(rng) : coordinate(rng);
              }
              std::vector<std::int32_t> si = i, sj = j, sk = k;
              // Lanes beyond the filter's offset limit from the first voxel are outside its
              // error bound: the exact test must decide them.
              int far = 0;
              for (int a = 0; a < n && in_view.filter.usable; ++a) {
                far += std::max({std::abs(i[a] - i[0]), std::abs(j[a] - j[0]), std::abs(k[a] - k[0])}) >
                       in_view.filter.max_offset;
              }
              VoxelTestStats stats;
              const int kept_simd =
                  KeepSurvivors(view, in_view, outside_carves, kernel, i.data(), j.data(), k.data(), n, &stats, leaf);
              const int kept_scalar = KeepSurvivors(view, in_view, outside_carves, VoxelTestKernel::kScalar, si.data(),
                                                    sj.data(), sk.data(), n);
              ASSERT_EQ(kept_simd, kept_scalar) << "n " << n << " distortion " << distortion;
              ASSERT_GE(stats.exact_lanes, far) << "n " << n << ": lanes far from the first voxel took the shortcut";
              far_lanes += far;
              ran.avx2_lanes += stats.avx2_lanes;
              ran.avx512_lanes += stats.avx512_lanes;
              for (int a = 0; a < kept_scalar; ++a) {
                ASSERT_EQ(std::tie(i[a], j[a], k[a]), std::tie(si[a], sj[a], sk[a])) << "voxel " << a;
                ASSERT_TRUE(Survives(view, in_view.At(in_view.RowStart(sj[a], sk[a]), si[a]), outside_carves));
              }
              lanes_checked += n;
              survivors += kept_scalar;
              carved += n - kept_scalar;
            }
        }
      }
    }
    EXPECT_EQ(lanes_checked, 2 * 4 * 2 * 2 * 612);
    EXPECT_GT(far_lanes, lanes_checked / 10);
    ExpectKernelRan(ran, kernel);
    // Both answers occur often: the comparison is not between two always-true tests.
    EXPECT_GT(survivors, lanes_checked / 10);
    EXPECT_GT(carved, lanes_checked / 10);
  }
}

// Leaves straddling the image border, where the shortcut is sure of lanes outside the image
// (they survive unseen unless outside_image_carves) next to lanes in the foreground box.
TEST_P(SimdVoxelTest, KeepsLeafLanesOutsideTheImage) {
  const VoxelTestKernel kernel = GetParam();
  std::mt19937 rng(17);
  const Rig rig = SmallRig(150);
  cv::Mat mask = cv::Mat::zeros(rig.camera.height, rig.camera.width, CV_8UC1);
  cv::Mat noise(rig.camera.height - 10, rig.camera.width - 10, CV_8UC1);
  cv::randu(noise, 0, 2);
  noise.copyTo(mask(cv::Rect(5, 5, noise.cols, noise.rows)));
  const CarvingView view("v", rig.camera, rig.CameraFromPlant(30), mask * 255);
  VoxelGrid grid;
  grid.origin_mm = {-1500, -1500, -500};
  grid.dims = {64, 64, 64};
  grid.voxel_mm = 3000.0 / 64;
  const GridInView in_view(view, grid);
  ASSERT_TRUE(in_view.filter.usable);
  std::uniform_int_distribution<int> corner(0, 64 - 8);
  int leaves = 0, unseen_survivors = 0, seen = 0;
  VoxelTestStats stats;
  std::vector<std::int32_t> i(512), j(512), k(512);
  for (int trial = 0; trial < 200000 && leaves < 60; ++trial) {
    const int i0 = corner(rng), j0 = corner(rng), k0 = corner(rng);
    int u = 0, v = 0;
    const Eigen::Vector3d q = in_view.At(in_view.RowStart(j0 + 4, k0 + 4), i0 + 4);
    if (!(q.z() > 2.0 * in_view.filter.min_depth_mm) || !view.PixelOfCameraPoint(q, &u, &v)) continue;
    const int outside = std::max({-u, -v, u - rig.camera.width + 1, v - rig.camera.height + 1});
    if (outside < -6 || outside > 6) continue;  // leaf centre within 6 px of the border
    ++leaves;
    int n = 0;
    for (int c = 0; c < 8; ++c)
      for (int b = 0; b < 8; ++b)
        for (int a = 0; a < 8; ++a, ++n) {
          i[n] = i0 + a;
          j[n] = j0 + b;
          k[n] = k0 + c;
        }
    n -= leaves % 5;
    for (const bool outside_carves : {false, true}) {
      std::vector<std::int32_t> ni = i, nj = j, nk = k, fi = i, fj = j, fk = k, si = i, sj = j, sk = k;
      const int near =
          KeepSurvivors(view, in_view, outside_carves, kernel, ni.data(), nj.data(), nk.data(), n, nullptr, true);
      const int unpromised =
          KeepSurvivors(view, in_view, outside_carves, kernel, fi.data(), fj.data(), fk.data(), n, &stats);
      const int reference =
          KeepSurvivors(view, in_view, outside_carves, VoxelTestKernel::kScalar, si.data(), sj.data(), sk.data(), n);
      ASSERT_EQ(near, reference) << "leaf " << leaves;
      ASSERT_EQ(unpromised, reference) << "leaf " << leaves;
      for (int a = 0; a < reference; ++a) {
        ASSERT_EQ(std::tie(ni[a], nj[a], nk[a]), std::tie(si[a], sj[a], sk[a]));
        ASSERT_EQ(std::tie(fi[a], fj[a], fk[a]), std::tie(si[a], sj[a], sk[a]));
        int pu = 0, pv = 0;
        const bool in_front = view.PixelOfCameraPoint(in_view.At(in_view.RowStart(sj[a], sk[a]), si[a]), &pu, &pv);
        const bool in_image = in_front && view.InImage(pu, pv);
        unseen_survivors += !outside_carves && !in_image;
        seen += in_image;
      }
    }
  }
  EXPECT_EQ(leaves, 60);
  // Both kinds of survivor occur many times: lanes that survive unseen and lanes in the box.
  EXPECT_GT(unseen_survivors, 2000);
  EXPECT_GT(seen, 2000);
  // ... and the SIMD shortcut, not the exact fallback, decides most of them.
  EXPECT_LT(stats.exact_lanes, stats.lanes / 10);
  ExpectKernelRan(stats, kernel);
}

// Leaf-sized voxel sets (within the filter's offset limit of the first voxel): every
// answer is Survives'. On a paper-resolution camera, where the single-precision shortcut
// decides most lanes and without its margins disagrees on voxels projecting next to pixel
// borders (so this test notices a missing margin); and with a raised depth limit, where
// lanes nearer than it and whole sets whose first voxel is nearer take the exact test.
TEST_P(SimdVoxelTest, SinglePrecisionShortcutNeedsItsMargins) {
  const VoxelTestKernel kernel = GetParam();
  std::mt19937 rng(11);
  Rig rig = SmallRig(6000, 3.0);  // three times the simulated lens' distortion
  rig.camera.k3 = -0.05;
  VoxelGrid plant;
  plant.origin_mm = {-80, -80, 250};
  plant.dims = {512, 512, 512};
  plant.voxel_mm = 0.3125;  // about a pixel at the plant
  // Pass 0 as the carver runs; pass 1 with the depth limit raised to the grid centre's
  // depth, so that half the lanes, and the sets whose first voxel is nearer, take the
  // exact paths (a larger limit only makes the margins more conservative).
  for (const bool raised_depth_limit : {false, true}) {
    const VoxelGrid& grid = plant;
    std::vector<CarvingView> views;
    std::vector<GridInView> exact, unguarded;
    for (int v = 0; v < 3; ++v) {
      const Eigen::Isometry3d pose = rig.CameraFromPlant(120.0 * v + 5);
      // Noise: a pixel off flips half the answers.
      cv::Mat mask(rig.camera.height, rig.camera.width, CV_8UC1);
      cv::randu(mask, 0, 2);
      views.emplace_back("v", rig.camera, pose, mask * 255);
      exact.emplace_back(views.back(), grid);
      unguarded.emplace_back(views.back(), grid, 0.0);
      if (raised_depth_limit) {
        const Eigen::Vector3d centre = grid.origin_mm + grid.dims.cast<double>() * (0.5 * grid.voxel_mm);
        const float centre_depth = float(views.back().ToCamera(centre).z());
        exact.back().filter.min_depth_mm = centre_depth;
        unguarded.back().filter.min_depth_mm = centre_depth;
      }
      ASSERT_TRUE(exact.back().filter.usable);
      EXPECT_GT(exact.back().filter.margin_u, 0.0f);
      EXPECT_GT(exact.back().filter.margin_v, 0.0f);
    }
    std::uniform_int_distribution<int> anchor(0, grid.dims.x() - 9), offset(0, 7);
    std::int64_t differ_without_margins = 0, survivors = 0;
    VoxelTestStats stats;
    std::vector<std::int32_t> i(512), j(512), k(512);
    for (int leaf = 0; leaf < 6000; ++leaf) {
      const int v = leaf % 3;
      const int i0 = anchor(rng), j0 = anchor(rng), k0 = anchor(rng);
      const int n = 1 + leaf % 509;
      for (int a = 0; a < 512; ++a) {
        i[a] = i0 + offset(rng);
        j[a] = j0 + offset(rng);
        k[a] = k0 + offset(rng);
      }
      std::vector<std::int32_t> si = i, sj = j, sk = k, ui = i, uj = j, uk = k;
      std::vector<std::int32_t> ni = i, nj = j, nk = k;
      const int fast = KeepSurvivors(views[v], exact[v], false, kernel, i.data(), j.data(), k.data(), n, &stats);
      const int reference =
          KeepSurvivors(views[v], exact[v], false, VoxelTestKernel::kScalar, si.data(), sj.data(), sk.data(), n);
      ASSERT_EQ(fast, reference) << "leaf " << leaf;
      for (int a = 0; a < fast; ++a) ASSERT_EQ(std::tie(i[a], j[a], k[a]), std::tie(si[a], sj[a], sk[a]));
      // Every voxel is within 7 of the first on each axis: the carver's promise holds.
      const int near =
          KeepSurvivors(views[v], exact[v], false, kernel, ni.data(), nj.data(), nk.data(), n, nullptr, true);
      ASSERT_EQ(near, reference) << "leaf " << leaf;
      for (int a = 0; a < near; ++a) ASSERT_EQ(std::tie(ni[a], nj[a], nk[a]), std::tie(si[a], sj[a], sk[a]));
      const int bare = KeepSurvivors(views[v], unguarded[v], false, kernel, ui.data(), uj.data(), uk.data(), n);
      bool same = bare == reference;
      for (int a = 0; same && a < bare; ++a) same = std::tie(ui[a], uj[a], uk[a]) == std::tie(si[a], sj[a], sk[a]);
      differ_without_margins += !same;
      survivors += reference;
    }
    EXPECT_GT(stats.exact_lanes, 0);
    ExpectKernelRan(stats, kernel);
    if (!raised_depth_limit) {
      // The plant projects into the images: half the voxels survive the noise, and the
      // shortcut decides most lanes (exact ones: ~4 margins per pixel, 2 axes).
      EXPECT_GT(survivors, stats.lanes / 4);
      EXPECT_LT(survivors, stats.lanes * 3 / 4);
      EXPECT_LT(stats.exact_lanes, stats.lanes / 10);
      EXPECT_GT(differ_without_margins, 0) << "no lane lands within float rounding of a pixel border: blind test";
      // Border lanes whose two possible pixels agree are decided without the exact test
      // (noise: about half of them); a wrong neighbour would show in ASSERT_EQ above.
      EXPECT_GT(stats.two_pixel_lanes, stats.exact_lanes / 4);
    } else {
      EXPECT_GT(stats.exact_lanes, stats.lanes / 3);
      EXPECT_LT(stats.exact_lanes, stats.lanes * 2 / 3);
    }
  }
}

// The pixel box (x0, y0, x1, y1) of the eight corners q0 + {0, ex} + {0, ey} + {0, ez},
// projected in double precision; all corners must be in front of the camera.
Eigen::Vector4d DoublePrecisionCornerBox(const Camera& camera, const Eigen::Vector3d& q0, const Eigen::Vector3d& ex,
                                         const Eigen::Vector3d& ey, const Eigen::Vector3d& ez) {
  Eigen::Vector4d box(1e300, 1e300, -1e300, -1e300);
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d q = q0 + ((c & 1) ? ex : Eigen::Vector3d::Zero()) + ((c & 2) ? ey : Eigen::Vector3d::Zero()) +
                              ((c & 4) ? ez : Eigen::Vector3d::Zero());
    EXPECT_GT(q.z(), 0.0);
    const Eigen::Vector2d p = camera.Project(q);
    box = Eigen::Vector4d(std::min(box[0], p.x()), std::min(box[1], p.y()), std::max(box[2], p.x()),
                          std::max(box[3], p.y()));
  }
  return box;
}

::testing::AssertionResult Contains(const Eigen::Vector4d& outer, const Eigen::Vector4d& inner) {
  if (outer[0] <= inner[0] && outer[1] <= inner[1] && outer[2] >= inner[2] && outer[3] >= inner[3]) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "box " << outer.transpose() << " does not contain " << inner.transpose();
}

// The single-precision corner projection the hierarchical carver's cell tests use must
// hold the double-precision box (so a cell it calls all background or all silhouette is),
// and be barely larger (so it decides as often).
TEST(CarvingSfs, SinglePrecisionCornerBoundsHoldTheDoubleBox) {
  if (!VoxelTestKernelAvailable(VoxelTestKernel::kAvx2)) GTEST_SKIP() << "no AVX2/FMA on this CPU";
  std::mt19937 random(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int compared = 0;
  for (const double distortion : {0.0, 1.0, 10.0}) {
    for (const int width : {600, 6000}) {
      const Rig rig = SmallRig(width, distortion);
      for (int trial = 0; trial < 400; ++trial) {
        const Eigen::Isometry3d pose = rig.CameraFromPlant(180.0 * (unit(random) + 1.0));
        const Eigen::Vector3d lo(400 * unit(random), 400 * unit(random), 500 + 500 * unit(random));
        const double side = std::pow(2.0, 1 + trial % 6);  // 2 .. 64 mm cells
        const Eigen::Vector3d q0 = pose * lo;
        const Eigen::Matrix3d& r = pose.linear();
        const Eigen::Vector3d ex = r.col(0) * side, ey = r.col(1) * side, ez = r.col(2) * side;
        double x0, y0, x1, y1;
        if (!ProjectedCornerBounds(rig.camera, q0, ex, ey, ez, &x0, &y0, &x1, &y1)) continue;
        const Eigen::Vector4d box = DoublePrecisionCornerBox(rig.camera, q0, ex, ey, ez);
        ASSERT_TRUE(Contains({x0, y0, x1, y1}, box)) << "trial " << trial;
        EXPECT_LT(box[0] - x0, 0.1);
        EXPECT_LT(box[1] - y0, 0.1);
        EXPECT_LT(x1 - box[2], 0.1);
        EXPECT_LT(y1 - box[3], 0.1);
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 2000);
  // Cells near the camera plane and far off the image: pixels up to ~1e6, where the float
  // error (~0.1 px) exceeds the 0.01 px floor and the bound's relative terms must hold.
  int far_compared = 0;
  for (const double distortion : {0.0, 10.0}) {
    const Rig rig = SmallRig(6000, distortion);
    for (int trial = 0; trial < 2000; ++trial) {
      const Eigen::Matrix3d r =
          Eigen::AngleAxisd(M_PI * unit(random), Eigen::Vector3d(unit(random), unit(random), unit(random)).normalized())
              .toRotationMatrix();
      const double side = 0.5 + 4 * (unit(random) + 1);
      const Eigen::Vector3d q0(400 * unit(random), 400 * unit(random), 2 + 30 * (unit(random) + 1));
      const Eigen::Vector3d ex = r.col(0) * side, ey = r.col(1) * side, ez = r.col(2) * side;
      double x0, y0, x1, y1;
      if (!ProjectedCornerBounds(rig.camera, q0, ex, ey, ez, &x0, &y0, &x1, &y1)) continue;
      const Eigen::Vector4d box = DoublePrecisionCornerBox(rig.camera, q0, ex, ey, ez);
      ASSERT_TRUE(Contains({x0, y0, x1, y1}, box)) << "far trial " << trial;
      ++far_compared;
    }
  }
  EXPECT_GT(far_compared, 1000);
  // A corner behind the camera: the caller must project in double.
  const Rig rig = SmallRig(600);
  double x0, y0, x1, y1;
  EXPECT_FALSE(ProjectedCornerBounds(rig.camera, {0, 0, -5}, {1, 0, 0}, {0, 1, 0}, {0, 0, 10}, &x0, &y0, &x1, &y1));
}

TEST(CarvingReducedCamera, ProjectionsScaleWithThePixelGrid) {
  const Rig rig = SmallRig(6000);
  for (const int r : {1, 2, 4, 8}) {
    const Camera reduced = ReduceCamera(rig.camera, r);
    EXPECT_EQ(reduced.width, (6000 + r - 1) / r);
    EXPECT_EQ(reduced.height, (4000 + r - 1) / r);
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(100, -50, 1700), Eigen::Vector3d(-400, 300, 1500)}) {
      const Eigen::Vector2d full = rig.camera.Project(p), small = reduced.Project(p);
      EXPECT_NEAR(small.x(), (full.x() + 0.5) / r - 0.5, 1e-9);
      EXPECT_NEAR(small.y(), (full.y() + 0.5) / r - 0.5, 1e-9);
    }
  }
  EXPECT_THROW(ReduceCamera(rig.camera, 0), InputError);
}

TEST(CarvingSfs, OptionsAreChecked) {
  SfsOptions o;
  o.leaf_cell_voxels = 0;
  EXPECT_THROW(o.Check(), InputError);
  o = SfsOptions();
  o.grid.voxel_mm = -1;
  EXPECT_THROW(o.Check(), InputError);
  // The default is the fastest kernel this CPU has; one it lacks is refused.
  o = SfsOptions();
  EXPECT_EQ(o.voxel_test, FastestVoxelTestKernel());
  EXPECT_NO_THROW(o.Check());
  for (const VoxelTestKernel kernel : {VoxelTestKernel::kScalar, VoxelTestKernel::kAvx2, VoxelTestKernel::kAvx512}) {
    o.voxel_test = kernel;
    if (VoxelTestKernelAvailable(kernel)) {
      EXPECT_NO_THROW(o.Check());
    } else {
      EXPECT_THROW(o.Check(), InputError);
    }
  }
  EXPECT_TRUE(VoxelTestKernelAvailable(VoxelTestKernel::kScalar));
  o.voxel_test = static_cast<VoxelTestKernel>(7);
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace panicle3d::carving
