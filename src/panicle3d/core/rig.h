#pragma once
// The turntable rig of docs/formats.md#units-and-frames: a fixed camera, the world frame
// W on the turntable (origin on the axis at the table top, +Z up the axis) and the plant
// frame P = W at the first view. At turn angle theta a plant point p is at Rz(theta)*p in W and at
// R_cw*Rz(theta)*p + t_cw in the camera.
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "panicle3d/core/camera.h"

namespace panicle3d {

struct Rig {
  Camera camera;
  Eigen::Matrix3d R_camera_from_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_camera_from_world_mm = Eigen::Vector3d::Zero();
  // Signed turntable speed omega; + is counter-clockwise seen from +Z (paper: 2 deg/s).
  double angular_speed_deg_per_s = 2.0;

  // Throws InputError naming `source` if the camera is invalid, R is not a rotation,
  // or any value is not finite.
  void Check(const std::string& source = "rig") const;

  // Camera-from-plant transform at turn angle theta (degrees).
  Eigen::Isometry3d CameraFromPlant(double theta_deg) const;
  // Camera centre expressed in the plant frame at turn angle theta.
  Eigen::Vector3d CameraCentreInPlant(double theta_deg) const;
};

// Rotation about +Z by theta degrees (right-handed).
Eigen::Matrix3d RotationZ(double theta_deg);

// Turn angle of a view captured at time_ms: theta = omega * (t - t0).
inline double TurnAngleDeg(double angular_speed_deg_per_s, double time_ms, double first_time_ms) {
  return angular_speed_deg_per_s * (time_ms - first_time_ms) / 1000.0;
}

}  // namespace panicle3d
