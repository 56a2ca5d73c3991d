// Uses the installed panicle3d as an outside program would: a rig and a voxel grid from
// core, projected by hand-checkable numbers, and one view carved by carving, whose
// survivors are worked out below. Exits non-zero on any mismatch.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/occupancy.h"
#include "panicle3d/carving/sfs.h"
#include "panicle3d/core/rig.h"
#include "panicle3d/core/voxel_grid.h"

namespace {

int failures = 0;

void Expect(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "consumer: wrong %s\n", what);
    ++failures;
  }
}

bool Near(const Eigen::Vector2d& a, double x, double y) {
  return std::abs(a.x() - x) < 1e-9 && std::abs(a.y() - y) < 1e-9;
}

}  // namespace

int main() {
  Expect(std::strcmp(PANICLE3D_VERSION, PANICLE3D_PACKAGE_VERSION) == 0, "version (libraries vs package config)");

  // A 640 x 480 pinhole camera without distortion, 994.5 mm above the table, looking
  // along +Z (up the turntable axis).
  panicle3d::Rig rig;
  rig.camera.width = 640;
  rig.camera.height = 480;
  rig.camera.fx = rig.camera.fy = 1000;
  rig.camera.cx = 320;
  rig.camera.cy = 240;
  rig.t_camera_from_world_mm = {0, 0, 994.5};
  rig.Check();

  // 20^3 voxels of 1 mm; voxel (i, j, k) has its centre at (i - 9.75, j - 9.5, k + 0.5).
  panicle3d::VoxelGrid grid;
  grid.origin_mm = {-10.25, -10, 0};
  grid.dims = {20, 20, 20};
  grid.voxel_mm = 1;
  grid.Check();

  // Voxel (15, 10, 5) at (5.25, 0.5, 5.5) is 1000 mm in front of the camera: at turn angle 0
  // it projects to (320 + 5.25, 240 + 0.5); turned by 90 degrees it is at (-0.5, 5.25, 5.5).
  const Eigen::Vector3d centre = grid.Centre(15, 10, 5);
  Expect(grid.VoxelOf(centre) == Eigen::Vector3i(15, 10, 5), "voxel of a centre");
  Expect(Near(rig.camera.Project(rig.CameraFromPlant(0) * centre), 325.25, 240.5), "projection at 0 degrees");
  Expect(Near(rig.camera.Project(rig.CameraFromPlant(90) * centre), 319.5, 245.25), "projection at 90 degrees");
  const Eigen::Vector3d ray = rig.camera.Unproject({325.25, 240.5});
  Expect(std::abs(ray.x() - 0.00525) < 1e-12 && std::abs(ray.y() - 0.0005) < 1e-12 && ray.z() == 1, "unprojection");

  // One view whose silhouette is the right half of the image (u >= 320). Every voxel is in
  // the image; voxel column i lands on pixel u = floor(320 + 1000 x / z + 0.5) with
  // x = i - 9.75 and z = k + 995 in [995, 1014]: u = 319 for i = 9 (x = -0.75) and u = 320
  // for i = 10 (x = 0.25), so exactly the columns i >= 10 survive, 10 * 20 * 20 voxels.
  cv::Mat mask(rig.camera.height, rig.camera.width, CV_8UC1, cv::Scalar(0));
  mask.colRange(320, rig.camera.width).setTo(1);
  const panicle3d::carving::CarvingView view("right half", rig.camera, rig.CameraFromPlant(0), mask);
  panicle3d::carving::SfsOptions options;
  options.grid = grid;
  options.Check();
  const panicle3d::carving::Occupancy carved = panicle3d::carving::CarveHierarchical({view}, options);
  Expect(carved.indices.size() == 4000, "number of voxels carving keeps");
  bool all_right = true;
  for (std::uint64_t index : carved.indices) all_right = all_right && grid.Coordinates(index).x() >= 10;
  Expect(all_right, "voxels carving keeps (a column i < 10)");

  if (failures) return 1;
  std::printf("consumer: panicle3d %s, %zu voxels kept, voxel test %s\n", PANICLE3D_VERSION, carved.indices.size(),
              panicle3d::carving::VoxelTestKernelName(options.voxel_test));
  return 0;
}
