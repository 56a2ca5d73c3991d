#pragma once
// JPEG decoding with libjpeg(-turbo) itself rather than through OpenCV, for one reason:
// libjpeg reports corrupt entropy-coded data and a premature end of file only as
// warnings, decodes on and fills what it could not read with garbage or grey, and
// OpenCV's decoder drops those warnings. A view decoded that way carves plant away in
// every reconstruction, so the caller must see them.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace panicle3d {

struct JpegDecodeResult {
  cv::Mat bgr;                            // CV_8UC3, ceil(w/reduction) x ceil(h/reduction); empty on error
  std::string error;                      // libjpeg's fatal error, when bgr is empty
  std::vector<std::string> corrupt_data;  // libjpeg's corrupt-data warnings, in the order given
};

// Decodes at 1/reduction (1, 2, 4 or 8) by libjpeg's DCT scaling, to BGR as OpenCV does
// (islow IDCT, fancy upsampling), with the pixels as stored: an EXIF orientation is not
// applied, since a rig is calibrated on the sensor's pixel grid. Greyscale JPEGs come out
// as three equal channels; CMYK ones are an error.
JpegDecodeResult DecodeJpeg(const std::vector<unsigned char>& bytes, int reduction);

}  // namespace panicle3d
