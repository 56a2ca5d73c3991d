#pragma once
// Plant/background segmentation of one turntable image (paper section 2.5, eq. 1), plus
// two alternatives for booths where eq. 1 does not apply (white walls): an HSV range and
// the colour difference to a photo of the empty booth. Every method returns the same
// mask layout (docs/formats.md#masks: CV_8UC1, 0 background, 255 plant).
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::silhouette {

enum class SilhouetteMethod { kEq1, kHsv, kBackground };

std::string ToString(SilhouetteMethod method);  // "eq1" | "hsv" | "background", as the `method` option spells it

struct SilhouetteOptions {
  SilhouetteMethod method = SilhouetteMethod::kEq1;  // default eq1 (the paper's)
  // eq1: b + g + r must exceed this (paper: m = 80).
  int min_sum = 80;
  // hsv: OpenCV 8-bit HSV (H in [0,180), S and V in [0,255]); a pixel is plant iff every
  // channel is within [low, high]. Defaults 20..100 / 40..255 / 40..255: yellow to green.
  int hsv_low_h = 20, hsv_high_h = 100;
  int hsv_low_s = 40, hsv_high_s = 255;
  int hsv_low_v = 40, hsv_high_v = 255;
  // background: plant iff the Euclidean BGR distance to the empty-booth photo exceeds
  // this (default 40, 8-bit units), then a morphological opening with a
  // (2r+1)x(2r+1) square removes noise specks thinner than it (cleanup_radius_px r = 1;
  // 0 disables it).
  double background_threshold = 40;
  int cleanup_radius_px = 1;
  // All methods: connected plant blobs (8-connected) smaller than this many pixels are
  // dropped; 0 (default, as in the paper) keeps everything.
  int min_blob_px = 0;

  void Declare(OptionSet& set);
  void Check() const;
};

// Eq. 1 of the paper: plant iff g/b >= 1, r/b >= 1 and b + g + r > m. Evaluated as
// g >= b and r >= b (the ratio tests multiplied by b), which is the same for b > 0 and
// defines b = 0: then g/b and r/b are +inf (or 0/0 when g or r is 0, taken as passing,
// since g >= 0 = b), so a pixel with b = 0 is plant iff the sum test passes.
inline bool IsPlantPixelEq1(std::uint8_t b, std::uint8_t g, std::uint8_t r, int min_sum) {
  return g >= b && r >= b && int(b) + int(g) + int(r) > min_sum;
}

// Mask of one 8-bit BGR image. `background` (8-bit BGR, same size) is required for the
// background method and ignored otherwise; throws InputError (naming `source`) on a
// size mismatch or a missing background.
cv::Mat ComputeSilhouette(const cv::Mat& bgr, const SilhouetteOptions& options, const cv::Mat& background = {},
                          const std::string& source = "image");

// Removes 8-connected foreground blobs with fewer than min_px pixels (in place).
void RemoveSmallBlobs(cv::Mat* mask, int min_px);

}  // namespace panicle3d::silhouette
