#pragma once
// PNG decoding with libpng itself rather than through OpenCV, whose decoder lets libpng
// print its own "libpng error: ..." line on stderr for a damaged file: every error here
// is returned, so the caller's one-line message naming the file is all a user sees.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace panicle3d {

struct PngDecodeResult {
  cv::Mat image;      // empty on error, or for a mask whose type is not 8-bit grey
  std::string error;  // libpng's error (a CRC error, truncated or invalid data), when image is empty
  int channels = 0;   // of the file: 1 grey, 2 grey + alpha, 3 colour (palette too), 4 colour + alpha
  int bit_depth = 0;  // of the file
};

// 8-bit BGR exactly as OpenCV's IMREAD_COLOR returns it: 16-bit samples stripped to their
// high byte, alpha dropped, palettes and grey expanded.
PngDecodeResult DecodePngBgr(const std::vector<unsigned char>& bytes);

// An 8-bit single-channel mask as stored (1, 2 and 4-bit grey expanded to 0..255, as
// OpenCV's IMREAD_UNCHANGED does); other types leave `image` empty with `error` empty and
// report `channels` and `bit_depth`, for the caller to name.
PngDecodeResult DecodePngMask(const std::vector<unsigned char>& bytes);

// True when `bytes` start with the PNG signature.
bool IsPng(const std::vector<unsigned char>& bytes);

}  // namespace panicle3d
