#include "panicle3d/carving/reduced_camera.h"

#include "panicle3d/core/error.h"

namespace panicle3d::carving {

Camera ReduceCamera(const Camera& camera, int reduction) {
  if (reduction < 1) ThrowInputError("`decode_reduction`: {} is invalid; give 1, 2, 4 or 8", reduction);
  if (reduction == 1) return camera;
  const double r = reduction;
  Camera out = camera;
  out.width = (camera.width + reduction - 1) / reduction;
  out.height = (camera.height + reduction - 1) / reduction;
  out.fx = camera.fx / r;
  out.fy = camera.fy / r;
  out.cx = (camera.cx + 0.5) / r - 0.5;
  out.cy = (camera.cy + 0.5) / r - 0.5;
  return out;
}

}  // namespace panicle3d::carving
