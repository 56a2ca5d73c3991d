#pragma once
// Renders one turntable view of a scene by ray casting through the rig's exact camera
// model (distortion included), so a plant point lands on the pixel the pipeline's own
// projection predicts. Edges are anti-aliased by adaptive supersampling.
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "panicle3d/core/rig.h"
#include "panicle3d/simulation/bvh.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::simulation {

struct RenderOptions {
  // Samples per pixel side where a pixel's 3x3 neighbourhood sees more than one object
  // (edges); uniform pixels take one sample at the centre.
  int supersampling = 3;
  // Sensor noise (near-Gaussian), standard deviation in 8-bit units.
  double noise_sigma = 2.0;
  // Lambert lighting from a lamp fixed in the room: ambient + diffuse * max(0, n.l).
  double ambient = 0.45;
  double diffuse = 0.65;
  // Direction toward the lamp in camera axes (x right, y down, z forward): upper left,
  // behind the camera.
  Eigen::Vector3d light_direction_camera{-0.35, -0.65, -0.68};
  // Dark booth wall (linear RGB); blue-dominant so eq. 1 rejects it.
  std::array<float, 3> background_rgb{0.035f, 0.04f, 0.075f};
  std::uint64_t noise_seed = 0;

  // Supersampling, noise and lighting. The booth colour is the renderer's scene, not a
  // setting, and `simulate` seeds the noise with its own seed.
  void Declare(OptionSet& set);
  void Check() const;
};

struct RenderedView {
  cv::Mat image_bgr;   // CV_8UC3
  cv::Mat silhouette;  // CV_8UC1, 255 where any sample of the pixel sees the plant
  cv::Mat panicle;     // CV_8UC1, 255 where at least half of the plant samples see panicle
};

// `view_index` decorrelates the noise of different views.
RenderedView RenderView(const std::vector<Primitive>& primitives, const Bvh& bvh, const Rig& rig, double theta_deg,
                        const RenderOptions& options, std::uint64_t view_index);

// First primitive hit by the ray from the camera through `pixel` at turn angle theta;
// -1 if none. For tests and visibility checks.
int CastPixelRay(const Bvh& bvh, const Rig& rig, double theta_deg, const Eigen::Vector2d& pixel, Hit* hit);

}  // namespace panicle3d::simulation
