#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "panicle3d/core/camera.h"
#include "panicle3d/core/error.h"

namespace panicle3d {
namespace {

Camera PaperCamera() {
  Camera c;
  c.width = 6000;
  c.height = 4000;
  c.fx = 4843.0;
  c.fy = 4841.0;
  c.cx = 3017.5;
  c.cy = 1987.5;
  c.k1 = -0.06;
  c.k2 = 0.04;
  c.p1 = 0.0005;
  c.p2 = -0.0003;
  c.k3 = 0.01;
  return c;
}

TEST(Camera, ProjectMatchesOpenCV) {
  const Camera c = PaperCamera();
  std::mt19937 random(7);
  std::uniform_real_distribution<double> xy(-700, 700), z(1200, 2500);
  std::vector<cv::Point3d> points;
  for (int i = 0; i < 200; ++i) points.emplace_back(xy(random), xy(random), z(random));
  const cv::Matx33d K(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const std::vector<double> dist{c.k1, c.k2, c.p1, c.p2, c.k3};
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, expected);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d p = c.Project({points[i].x, points[i].y, points[i].z});
    EXPECT_NEAR(p.x(), expected[i].x, 1e-6);
    EXPECT_NEAR(p.y(), expected[i].y, 1e-6);
  }
}

TEST(Camera, DistortionTermsAreOpenCVsPolynomial) {
  Camera c;
  c.k1 = 0.1;
  c.k2 = -0.2;
  c.k3 = 0.4;
  c.p1 = 0.01;
  c.p2 = 0.02;
  // At (0.5, 0.5): r^2 = 0.5, radial 1 + 0.05 - 0.05 + 0.05.
  const Camera::DistortionTerms t = c.DistortionAt(0.5, 0.5);
  EXPECT_DOUBLE_EQ(t.radial, 1.05);
  EXPECT_DOUBLE_EQ(t.tx_p1, 0.005);  // 2 p1 x y
  EXPECT_DOUBLE_EQ(t.tx_p2, 0.02);   // p2 (r^2 + 2 x^2)
  EXPECT_DOUBLE_EQ(t.ty_p1, 0.01);   // p1 (r^2 + 2 y^2)
  EXPECT_DOUBLE_EQ(t.ty_p2, 0.01);   // 2 p2 x y
  const Eigen::Vector2d d = c.Distort({0.5, 0.5});
  EXPECT_DOUBLE_EQ(d.x(), 0.5 * 1.05 + 0.025);
  EXPECT_DOUBLE_EQ(d.y(), 0.5 * 1.05 + 0.02);
  // Undistort inverts Distort through the same terms.
  const Eigen::Vector2d back = c.Undistort(d);
  EXPECT_NEAR(back.x(), 0.5, 1e-12);
  EXPECT_NEAR(back.y(), 0.5, 1e-12);
}

TEST(Camera, UnprojectInvertsProjectAcrossTheWholeImage) {
  const Camera c = PaperCamera();
  for (double u : {0.0, 1.0, 1500.5, 3000.0, 4500.0, 5999.0}) {
    for (double v : {0.0, 2.0, 1000.0, 2000.0, 3999.0}) {
      const Eigen::Vector3d ray = c.Unproject({u, v});
      EXPECT_DOUBLE_EQ(ray.z(), 1.0);
      const Eigen::Vector2d back = c.Project(ray * 1734.0);
      EXPECT_NEAR(back.x(), u, 1e-7) << u << "," << v;
      EXPECT_NEAR(back.y(), v, 1e-7) << u << "," << v;
    }
  }
}

TEST(Camera, UndistortMatchesOpenCV) {
  const Camera c = PaperCamera();
  const cv::Matx33d K(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const std::vector<double> dist{c.k1, c.k2, c.p1, c.p2, c.k3};
  std::vector<cv::Point2d> pixels{{10, 10}, {5990, 3990}, {3000, 2000}, {100, 3900}}, normalised;
  cv::undistortPoints(pixels, normalised, K, dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector3d ray = c.Unproject({pixels[i].x, pixels[i].y});
    EXPECT_NEAR(ray.x(), normalised[i].x, 1e-9);
    EXPECT_NEAR(ray.y(), normalised[i].y, 1e-9);
  }
}

TEST(Camera, CheckRejectsImpossibleValues) {
  Camera c = PaperCamera();
  EXPECT_NO_THROW(c.Check());
  c.fx = -1;
  EXPECT_THROW(c.Check("camera.yml"), InputError);
  c = PaperCamera();
  c.width = 0;
  EXPECT_THROW(c.Check(), InputError);
  c = PaperCamera();
  c.k1 = std::numeric_limits<double>::quiet_NaN();
  try {
    c.Check("cam.yml");
    FAIL() << "NaN accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cam.yml"), std::string::npos);
  }
}

}  // namespace
}  // namespace panicle3d
