#pragma once
// OpenCV's pinhole camera with the five-coefficient distortion model (k1 k2 p1 p2 k3),
// implemented here (not via cv::projectPoints) so the hot loops of carving and
// rendering can call it per point without allocation; tests check it against OpenCV.
#include <string>

#include <Eigen/Core>

namespace panicle3d {

struct Camera {
  int width = 0;  // image size in pixels
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;          // camera matrix, pixels
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;  // OpenCV distortion coefficients

  // Throws InputError (naming `source`) when sizes or focal lengths are impossible or
  // any value is not finite.
  void Check(const std::string& source = "camera") const;

  // The distortion model at normalised coordinates (x, y), the one place it is written:
  // Distort(x, y) = (x radial + tx_p1 + tx_p2, y radial + ty_p1 + ty_p2). The tangential
  // terms stay apart because Distort and Undistort sum them in different orders, and
  // their roundings are part of what carving and splatting compute.
  struct DistortionTerms {
    double radial;        // 1 + k1 r^2 + k2 r^4 + k3 r^6
    double tx_p1, tx_p2;  // 2 p1 x y, p2 (r^2 + 2 x^2)
    double ty_p1, ty_p2;  // p1 (r^2 + 2 y^2), 2 p2 x y
  };
  DistortionTerms DistortionAt(double x, double y) const {
    const double r2 = x * x + y * y;
    return {1 + r2 * (k1 + r2 * (k2 + r2 * k3)), 2 * p1 * x * y, p2 * (r2 + 2 * x * x), p1 * (r2 + 2 * y * y),
            2 * p2 * x * y};
  }

  // Normalised image coordinates (x/z, y/z) -> distorted normalised coordinates.
  // Inline with Project: carving and splatting call them per voxel and view, where an
  // out-of-line call costs a large share of the work.
  Eigen::Vector2d Distort(const Eigen::Vector2d& undistorted) const {
    const double x = undistorted.x(), y = undistorted.y();
    const DistortionTerms d = DistortionAt(x, y);
    return {x * d.radial + d.tx_p1 + d.tx_p2, y * d.radial + d.ty_p1 + d.ty_p2};
  }
  // Inverse of Distort by fixed-point iteration (as cv::undistortPoints), refined
  // until the residual is below 1e-12 or 50 iterations.
  Eigen::Vector2d Undistort(const Eigen::Vector2d& distorted) const;

  // Camera-frame point (OpenCV axes, z forward, z > 0) -> pixel coordinates, where the
  // centre of pixel (u, v) is at (u, v) as in OpenCV.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_camera) const {
    const Eigen::Vector2d d = Distort({point_camera.x() / point_camera.z(), point_camera.y() / point_camera.z()});
    return {fx * d.x() + cx, fy * d.y() + cy};
  }
  // Pixel -> viewing ray direction in the camera frame, scaled so that z = 1.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const;

  bool InImage(const Eigen::Vector2d& pixel) const {
    return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < width - 0.5 && pixel.y() < height - 0.5;
  }
  bool HasDistortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }
};

}  // namespace panicle3d
