#include "panicle3d/simulation/simulated_rig.h"

#include <cmath>

#include "panicle3d/core/error.h"

namespace panicle3d::simulation {

Rig MakeSimulatedRig(const SimulatedRigOptions& o) {
  o.Check();
  Rig rig;
  Camera& c = rig.camera;
  c.width = o.width;
  c.height = o.height;
  c.fx = c.fy = o.focal_mm / o.sensor_width_mm * o.width;
  c.cx = 0.5 * o.width - 0.5 + o.principal_offset_x * o.width;
  c.cy = 0.5 * o.height - 0.5 + o.principal_offset_y * o.height;
  c.k1 = o.k1;
  c.k2 = o.k2;
  c.p1 = o.p1;
  c.p2 = o.p2;
  c.k3 = o.k3;

  // The room's "up" differs from the turntable axis (+Z of W) by the tilt; the camera is
  // level in the room.
  const double azimuth = o.axis_tilt_azimuth_deg * M_PI / 180.0;
  const Eigen::Vector3d tilt_axis(std::cos(azimuth), std::sin(azimuth), 0.0);
  const Eigen::Vector3d room_up =
      Eigen::AngleAxisd(o.axis_tilt_deg * M_PI / 180.0, tilt_axis) * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d centre(o.camera_distance_mm, 0.0, o.camera_height_mm);
  const Eigen::Vector3d target(0.0, 0.0, o.target_height_mm);
  const Eigen::Vector3d forward = (target - centre).normalized();
  const Eigen::Vector3d right = forward.cross(room_up).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  rig.R_camera_from_world.row(0) = right.transpose();
  rig.R_camera_from_world.row(1) = down.transpose();
  rig.R_camera_from_world.row(2) = forward.transpose();
  rig.t_camera_from_world_mm = -rig.R_camera_from_world * centre;
  rig.angular_speed_deg_per_s = o.angular_speed_deg_per_s;
  return rig;
}

}  // namespace panicle3d::simulation
