#include "panicle3d/core/rig.h"

#include <cmath>

#include "panicle3d/core/error.h"

namespace panicle3d {

Eigen::Matrix3d RotationZ(double theta_deg) {
  return Eigen::AngleAxisd(theta_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

void Rig::Check(const std::string& source) const {
  camera.Check(source);
  if (!R_camera_from_world.allFinite() || !t_camera_from_world_mm.allFinite() ||
      !std::isfinite(angular_speed_deg_per_s)) {
    ThrowInputError("{}: rig pose contains a non-finite value; recalibrate the turntable", source);
  }
  const double orthogonality =
      (R_camera_from_world * R_camera_from_world.transpose() - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality > 1e-6 || R_camera_from_world.determinant() < 0) {
    ThrowInputError("{}: R_camera_from_world is not a rotation matrix (|R R^T - I| = {:.2e}); "
                    "recalibrate the turntable",
                    source, orthogonality);
  }
}

Eigen::Isometry3d Rig::CameraFromPlant(double theta_deg) const {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = R_camera_from_world * RotationZ(theta_deg);
  pose.translation() = t_camera_from_world_mm;
  return pose;
}

Eigen::Vector3d Rig::CameraCentreInPlant(double theta_deg) const {
  return CameraFromPlant(theta_deg).inverse().translation();
}

}  // namespace panicle3d
