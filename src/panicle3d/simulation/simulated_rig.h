#pragma once
// The paper's booth as a rig: a fixed DSLR (EOS 760D, 18 mm lens on a 22.3 mm-wide
// sensor) about 1.7 m from a turntable turning at 2 deg/s whose axis is slightly tilted.
#include "panicle3d/core/rig.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::simulation {

struct SimulatedRigOptions {
  int width = 6000;  // pixels
  int height = 4000;
  double focal_mm = 18.0;                                             // lens focal length
  double sensor_width_mm = 22.3;                                      // APS-C sensor width
  double principal_offset_x = 0.003;                                  // principal point offset, fraction of width
  double principal_offset_y = -0.003;                                 // ... of height
  double k1 = -0.06, k2 = 0.04, p1 = 0.0005, p2 = -0.0003, k3 = 0.0;  // mild barrel distortion
  double camera_distance_mm = 1700.0;                                 // horizontal distance from the turntable axis
  double camera_height_mm = 600.0;                                    // above the table top
  double target_height_mm = 480.0;                                    // point on the axis the camera aims at
  double axis_tilt_deg = 1.5;                                         // turntable axis vs. the room's vertical
  double axis_tilt_azimuth_deg = 30.0;                                // direction of that tilt
  double angular_speed_deg_per_s = 2.0;                               // signed turntable speed

  void Declare(OptionSet& set);
  void Check() const;
};

// Camera in the X-Z half-plane x > 0 of the world frame, looking at the axis.
Rig MakeSimulatedRig(const SimulatedRigOptions& options);

}  // namespace panicle3d::simulation
