#pragma once
// camera.yml and rig.yml (docs/formats.md#camera-and-rig-yml), in OpenCV FileStorage YAML
// so that files written by OpenCV's own calibration samples (and by hand) are read as
// they are.
#include <filesystem>
#include <optional>

#include "panicle3d/core/camera.h"
#include "panicle3d/core/rig.h"

namespace panicle3d {

// Reads image_width, image_height, camera_matrix (3x3, [fx 0 cx; 0 fy cy; 0 0 1]) and
// distortion_coefficients (4 or 5 values: k1 k2 p1 p2 [k3]); rms_reprojection_error_px
// is optional and ignored. Throws InputError naming the file and the key.
Camera ReadCameraYaml(const std::filesystem::path& path);
// Writes atomically; doubles are written with 17 significant digits, so they read back
// bit-exactly.
void WriteCameraYaml(const std::filesystem::path& path, const Camera& camera,
                     std::optional<double> rms_reprojection_error_px = std::nullopt);

// camera.yml keys plus R_camera_from_world (3x3), t_camera_from_world_mm (3x1) and
// angular_speed_deg_per_s; checked with Rig::Check.
Rig ReadRigYaml(const std::filesystem::path& path);
void WriteRigYaml(const std::filesystem::path& path, const Rig& rig);

}  // namespace panicle3d
