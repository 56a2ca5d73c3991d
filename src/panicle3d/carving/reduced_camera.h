#pragma once
// The camera of an image decoded at 1/reduction of its size (JPEG DCT scaling or area
// resize to ceil(w/R) x ceil(h/R)). Pixel centres follow OpenCV's convention (centre of
// pixel u at u), so a full-resolution coordinate x maps to (x + 0.5)/R - 0.5: the edge
// of the image (-0.5) stays the edge. Distortion acts on normalised coordinates and is
// unchanged.
#include "panicle3d/core/camera.h"

namespace panicle3d::carving {

// reduction >= 1; 1 returns the camera unchanged. Throws InputError for reduction < 1.
Camera ReduceCamera(const Camera& camera, int reduction);

}  // namespace panicle3d::carving
