#include "panicle3d/core/camera.h"

#include <cmath>
#include <string>

#include "panicle3d/core/error.h"

namespace panicle3d {

void Camera::Check(const std::string& source) const {
  if (width <= 0 || height <= 0 || width > 100000 || height > 100000) {
    ThrowInputError("{}: image size {}x{} is impossible; give image_width and image_height in pixels", source, width,
                    height);
  }
  for (double v : {fx, fy, cx, cy, k1, k2, p1, p2, k3}) {
    if (!std::isfinite(v)) {
      ThrowInputError("{}: camera parameters contain a non-finite value; recalibrate", source);
    }
  }
  if (fx <= 0 || fy <= 0) {
    ThrowInputError("{}: focal lengths fx={} fy={} must be positive", source, fx, fy);
  }
}

Eigen::Vector2d Camera::Undistort(const Eigen::Vector2d& distorted) const {
  if (!HasDistortion()) return distorted;
  Eigen::Vector2d p = distorted;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const DistortionTerms d = DistortionAt(p.x(), p.y());
    const double dx = d.tx_p1 + d.tx_p2, dy = d.ty_p1 + d.ty_p2;
    const Eigen::Vector2d next((distorted.x() - dx) / d.radial, (distorted.y() - dy) / d.radial);
    const double change = (next - p).squaredNorm();
    p = next;
    if (change < 1e-24) break;
  }
  return p;
}

Eigen::Vector3d Camera::Unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d n = Undistort({(pixel.x() - cx) / fx, (pixel.y() - cy) / fy});
  return {n.x(), n.y(), 1.0};
}

}  // namespace panicle3d
