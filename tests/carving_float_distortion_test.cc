// The SIMD voxel-test kernels' single-precision lens distortion against Camera::Distort,
// lane by lane on random normalised points over the single-precision filter's whole
// domain: within the rounding bound its margins rest on, and the eight- and sixteen-wide
// forms the same bit for bit.
#include <cmath>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "panicle3d/carving/voxel_test.h"

namespace panicle3d::carving {
namespace {

Camera MakeCamera(int width, int height, double focal_px, double k1, double k2, double p1, double p2, double k3) {
  Camera c;
  c.width = width;
  c.height = height;
  c.fx = focal_px;
  c.fy = focal_px * 1.0004;
  c.cx = 0.503 * width;
  c.cy = 0.497 * height;
  c.k1 = k1;
  c.k2 = k2;
  c.p1 = p1;
  c.p2 = p2;
  c.k3 = k3;
  return c;
}

// The paper's DSLR, the simulator's default lens, and a wide-angle lens with strong
// barrel and tangential distortion and an r^6 term.
std::vector<Camera> Cameras() {
  return {MakeCamera(6000, 4000, 4843, -0.06, 0.04, 0.0005, -0.0003, 0.01),
          MakeCamera(1500, 1000, 1211, -0.06, 0.04, 0.0005, -0.0003, 0.0),
          MakeCamera(420, 280, 226, -0.18, 0.03, 0.004, -0.003, -0.02)};
}

// The filter's domain: normalised radius up to 1.25 image half-diagonals, as
// MakeSinglePrecisionFilter sets it.
double FilterRadius(const Camera& c) {
  const double hx = (std::max(c.cx, c.width - c.cx) + 1.0) / c.fx, hy = (std::max(c.cy, c.height - c.cy) + 1.0) / c.fy;
  return 1.25 * std::sqrt(hx * hx + hy * hy);
}

// Float points uniform over the disc of radius rho, with some on its rim, on the axes
// and at the centre; a multiple of 16.
void RandomPoints(double rho, std::mt19937* rng, std::vector<float>* x, std::vector<float>* y) {
  std::uniform_real_distribution<double> unit(0, 1), angle(0, 2 * M_PI);
  const int n = 16 * 2048;
  x->resize(n);
  y->resize(n);
  for (int a = 0; a < n; ++a) {
    // Inside rho after rounding to float.
    const double r = (a % 64 == 0 ? 1.0 : std::sqrt(unit(*rng))) * rho * (1 - 1e-6);
    const double t = a % 97 == 0 ? M_PI / 2 * (a % 4) : angle(*rng);
    (*x)[a] = float(r * std::cos(t));
    (*y)[a] = float(r * std::sin(t));
  }
  (*x)[1] = (*y)[1] = 0.0f;
}

class FloatDistortionTest : public ::testing::TestWithParam<VoxelTestKernel> {
 protected:
  void SetUp() override {
    if (!VoxelTestKernelAvailable(GetParam())) GTEST_SKIP() << "this CPU has no " << VoxelTestKernelName(GetParam());
  }
};
INSTANTIATE_TEST_SUITE_P(CarvingFloatDistortion, FloatDistortionTest,
                         ::testing::Values(VoxelTestKernel::kAvx2, VoxelTestKernel::kAvx512),
                         [](const ::testing::TestParamInfo<VoxelTestKernel>& info) {
                           return info.param == VoxelTestKernel::kAvx2 ? "Avx2" : "Avx512";
                         });

TEST_P(FloatDistortionTest, EveryLaneIsWithinTheFiltersRoundingBoundOfCameraDistort) {
  const std::size_t lanes = GetParam() == VoxelTestKernel::kAvx512 ? 16 : 8;
  std::mt19937 rng(31);
  for (const Camera& camera : Cameras()) {
    const double rho = FilterRadius(camera);
    const double bound = FloatDistortionRounding(BoundDistortion(camera, rho * rho), rho);
    std::vector<float> x, y;
    RandomPoints(rho, &rng, &x, &y);
    std::vector<float> dx(x.size()), dy(x.size());
    ASSERT_TRUE(DistortAsKernel(GetParam(), camera, x.data(), y.data(), int(x.size()), dx.data(), dy.data()));
    double worst = 0;
    for (std::size_t a = 0; a < x.size(); ++a) {
      const Eigen::Vector2d exact = camera.Distort({double(x[a]), double(y[a])});
      const double ex = std::abs(double(dx[a]) - exact.x()), ey = std::abs(double(dy[a]) - exact.y());
      ASSERT_LE(ex, bound) << "lane " << a % lanes << " of point " << a << " (" << x[a] << ", " << y[a] << ")";
      ASSERT_LE(ey, bound) << "lane " << a % lanes << " of point " << a << " (" << x[a] << ", " << y[a] << ")";
      worst = std::max({worst, ex, ey});
    }
    // Float arithmetic does round: the bound is met by a form that differs.
    EXPECT_GT(worst, 0.0);
    EXPECT_LT(worst, bound);
  }
}

TEST(CarvingFloatDistortion, EightAndSixteenLanesAgreeBitForBit) {
  if (!VoxelTestKernelAvailable(VoxelTestKernel::kAvx512)) GTEST_SKIP() << "no AVX-512 on this CPU";
  std::mt19937 rng(37);
  for (const Camera& camera : Cameras()) {
    std::vector<float> x, y;
    RandomPoints(FilterRadius(camera), &rng, &x, &y);
    const int n = int(x.size());
    std::vector<float> dx8(n), dy8(n), dx16(n), dy16(n);
    ASSERT_TRUE(DistortAsKernel(VoxelTestKernel::kAvx2, camera, x.data(), y.data(), n, dx8.data(), dy8.data()));
    ASSERT_TRUE(DistortAsKernel(VoxelTestKernel::kAvx512, camera, x.data(), y.data(), n, dx16.data(), dy16.data()));
    EXPECT_EQ(std::memcmp(dx8.data(), dx16.data(), sizeof(float) * n), 0);
    EXPECT_EQ(std::memcmp(dy8.data(), dy16.data(), sizeof(float) * n), 0);
  }
}

TEST(CarvingFloatDistortion, TheScalarKernelHasNoVectorForm) {
  std::vector<float> x(16, 0.1f), y(16, 0.2f), dx(16, -1.0f), dy(16, -1.0f);
  EXPECT_FALSE(DistortAsKernel(VoxelTestKernel::kScalar, Cameras()[0], x.data(), y.data(), 16, dx.data(), dy.data()));
  EXPECT_EQ(dx[0], -1.0f);
}

}  // namespace
}  // namespace panicle3d::carving
