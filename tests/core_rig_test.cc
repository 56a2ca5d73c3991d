#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/rig.h"
#include "panicle3d/core/view_source.h"
#include "panicle3d/core/voxel_grid.h"
#include "panicle3d/simulation/simulated_rig.h"
#include "test_support.h"

namespace panicle3d {
namespace {

TEST(Rig, PointOnTheAxisProjectsToTheSamePixelInEveryView) {
  const Rig rig = simulation::MakeSimulatedRig({});
  for (double z : {0.0, 250.0, 800.0}) {
    const Eigen::Vector3d on_axis(0, 0, z);
    const Eigen::Vector2d first = rig.camera.Project(rig.CameraFromPlant(0.0) * on_axis);
    for (double theta = 4.0; theta < 360.0; theta += 4.0) {
      const Eigen::Vector2d p = rig.camera.Project(rig.CameraFromPlant(theta) * on_axis);
      EXPECT_NEAR((p - first).norm(), 0.0, 1e-9) << theta;
    }
  }
}

TEST(Rig, TurningFollowsTheDesignConvention) {
  const Rig rig = simulation::MakeSimulatedRig({});
  // A point on +X of the plant faces the camera at theta = 0 (camera in x > 0) ...
  const Eigen::Vector3d p(100, 0, 400);
  const double depth_front = (rig.CameraFromPlant(0.0) * p).z();
  const double depth_back = (rig.CameraFromPlant(180.0) * p).z();
  EXPECT_NEAR(depth_back - depth_front, 200.0, 15.0);
  // ... and omega > 0 is counter-clockwise seen from +Z: after +90 deg it is at +Y in W.
  const Eigen::Vector3d in_world = RotationZ(90.0) * p;
  EXPECT_NEAR(in_world.x(), 0.0, 1e-9);
  EXPECT_NEAR(in_world.y(), 100.0, 1e-9);
  EXPECT_DOUBLE_EQ(TurnAngleDeg(2.0, 38000.0, 36000.0), 4.0);
  EXPECT_DOUBLE_EQ(TurnAngleDeg(-2.0, 37000.0, 36000.0), -2.0);
}

TEST(Rig, CameraCentreIsWhereTheCameraIs) {
  simulation::SimulatedRigOptions options;
  const Rig rig = simulation::MakeSimulatedRig(options);
  const Eigen::Vector3d c = rig.CameraCentreInPlant(0.0);
  EXPECT_NEAR(c.x(), options.camera_distance_mm, 1e-9);
  EXPECT_NEAR(c.y(), 0.0, 1e-9);
  EXPECT_NEAR(c.z(), options.camera_height_mm, 1e-9);
  EXPECT_NEAR((rig.CameraFromPlant(37.0) * rig.CameraCentreInPlant(37.0)).norm(), 0.0, 1e-9);
  // The axis tilt shows as the image of the axis leaning by about the tilt angle.
  const Eigen::Vector2d low = rig.camera.Project(rig.CameraFromPlant(0) * Eigen::Vector3d(0, 0, 200));
  const Eigen::Vector2d high = rig.camera.Project(rig.CameraFromPlant(0) * Eigen::Vector3d(0, 0, 800));
  const double lean_deg = std::atan2(std::abs(high.x() - low.x()), low.y() - high.y()) * 180 / M_PI;
  EXPECT_GT(lean_deg, 0.3);
  EXPECT_LT(lean_deg, 3.0);
}

TEST(Rig, CheckRejectsANonRotation) {
  Rig rig = simulation::MakeSimulatedRig({});
  EXPECT_NO_THROW(rig.Check());
  rig.R_camera_from_world(0, 0) *= 1.1;
  EXPECT_THROW(rig.Check("rig.yml"), InputError);
}

TEST(VoxelGrid, DefaultIsThePapersGrid) {
  const VoxelGrid grid;
  EXPECT_EQ(grid.VoxelCount(), 1024ull * 1024ull * 1000ull);
  const Eigen::Vector3d c = grid.Centre(0, 0, 0);
  EXPECT_DOUBLE_EQ(c.x(), -511.5);
  EXPECT_DOUBLE_EQ(c.z(), 0.5);
  const Eigen::Vector3i v(1023, 17, 999);
  EXPECT_EQ(grid.Coordinates(grid.Index(v.x(), v.y(), v.z())), v);
  EXPECT_EQ(grid.VoxelOf(grid.Centre(5, 6, 7)), Eigen::Vector3i(5, 6, 7));
}

TEST(VoxelGrid, CheckRejectsImpossibleGrids) {
  VoxelGrid grid;
  grid.voxel_mm = 0;
  EXPECT_THROW(grid.Check(), InputError);
  grid = VoxelGrid();
  grid.dims = {0, 10, 10};
  EXPECT_THROW(grid.Check(), InputError);
  grid.dims = {65536, 65536, 65536};
  EXPECT_THROW(grid.Check(), InputError);
}

}  // namespace
}  // namespace panicle3d

namespace panicle3d {
namespace {

TEST(ResolveViews, FromTimestampsAnglesOrEvenly) {
  testing::ScratchDir scratch;
  std::filesystem::create_directories(scratch / "images");
  for (const char* name : {"b.png", "a.png", "c.png"}) {
    cv::imwrite((scratch / "images" / name).string(), cv::Mat(4, 6, CV_8UC3, cv::Scalar(1, 2, 3)));
  }
  std::ofstream(scratch / "timestamps.txt") << "c.png 5000\na.png 1000\nb.png 3000\n";
  std::ofstream(scratch / "angles.txt") << "a.png 10\nb.png 130\nc.png 250\n";
  Rig rig;
  rig.camera.width = 6;
  rig.camera.height = 4;
  rig.camera.fx = rig.camera.fy = 10;
  rig.angular_speed_deg_per_s = -2.0;
  ViewSourceOptions source;
  source.timestamps = scratch / "timestamps.txt";
  auto views = ResolveViews(scratch / "images", source, rig);
  ASSERT_EQ(views.size(), 3u);
  EXPECT_EQ(views[0].file_name, "a.png");
  EXPECT_DOUBLE_EQ(views[2].theta_deg, -8.0);
  EXPECT_EQ(views[1].image_path, scratch / "images" / "b.png");
  source = {};
  source.angles_file = scratch / "angles.txt";
  EXPECT_DOUBLE_EQ(ResolveViews(scratch / "images", source, rig)[1].theta_deg, 130.0);
  source = {};
  source.views_evenly = 3;
  views = ResolveViews(scratch / "images", source, rig);
  EXPECT_DOUBLE_EQ(views[2].theta_deg, 240.0);
  EXPECT_EQ(views[2].file_name, "c.png");
  source.views_evenly = 4;
  EXPECT_THROW(ResolveViews(scratch / "images", source, rig), InputError);
  source.timestamps = scratch / "timestamps.txt";
  EXPECT_THROW(ResolveViews(scratch / "images", source, rig), InputError) << "two sources at once";
}

TEST(ResolveViews, MissingOrUnlistedImagesAreErrors) {
  testing::ScratchDir scratch;
  std::filesystem::create_directories(scratch / "images");
  cv::imwrite((scratch / "images" / "a.png").string(), cv::Mat(4, 6, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite((scratch / "images" / "b.png").string(), cv::Mat(4, 6, CV_8UC3, cv::Scalar(1, 2, 3)));
  Rig rig;
  ViewSourceOptions source;
  source.timestamps = scratch / "t.txt";
  std::ofstream(scratch / "t.txt") << "a.png 0\nb.png 2000\nz.png 4000\n";
  try {
    ResolveViews(scratch / "images", source, rig);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("z.png"), std::string::npos) << e.what();
  }
  std::ofstream(scratch / "t.txt") << "a.png 0\n";
  try {
    ResolveViews(scratch / "images", source, rig);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("b.png"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace panicle3d
