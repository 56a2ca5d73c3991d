#pragma once
// Image and mask files. Decoding is the slowest part of loading a 90-view, 24-MP plant, so
// reduced-resolution reads let libjpeg skip most of the work instead of decoding at full
// size and shrinking afterwards.
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace panicle3d {

// The views a caller accepts although libjpeg found their data corrupt (ReadImage), one
// line each, for its report; shared by the threads decoding a plant's views.
class CorruptImageLog {
 public:
  void Add(const std::string& line);
  // Sorted and without repeats (a view decoded twice is noted once), so the report does
  // not depend on thread timing.
  std::vector<std::string> Lines() const;

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> lines_;
};

// 8-bit BGR, the pixels as stored (an EXIF orientation is not applied). reduction 1, 2,
// 4 or 8: JPEG is decoded at reduced size by libjpeg's DCT scaling (core/jpeg_decode.h,
// size ceil(w/n) x ceil(h/n)); other formats are decoded then resized with INTER_AREA to
// the same ceil(w/n) x ceil(h/n). Throws InputError for a missing, unreadable or
// undecodable file, and for a JPEG with corrupt data or a premature end ("corrupt JPEG
// data ...; re-export or remove it"), unless `accept_corrupt` is given: then such a view
// is returned as libjpeg decoded it and noted there.
cv::Mat ReadImage(const std::filesystem::path& path, int reduction = 1, CorruptImageLog* accept_corrupt = nullptr);
// The size ReadImage returns for a full_size view at `reduction`: ceil(w/n) x ceil(h/n).
inline cv::Size ReducedImageSize(cv::Size full_size, int reduction) {
  return {(full_size.width + reduction - 1) / reduction, (full_size.height + reduction - 1) / reduction};
}

// 8-bit single-channel, returned as 0/255. Accepts 0 = background and 1 or 255 =
// foreground; rejects any other value, multi-channel or non-8-bit masks, and (when
// expected_size is not empty) a size different from expected_size, naming both sizes.
cv::Mat ReadMask(const std::filesystem::path& path, cv::Size expected_size = {});

// Writes a PNG (the path must end in .png) with every non-zero pixel as 255, atomically.
// Throws InputError unless mask is non-empty CV_8UC1.
void WriteMask(const std::filesystem::path& path, const cv::Mat& mask);

// Writes 8-bit BGR (or 8-bit grey) as .jpg/.jpeg/.png/.tif/.tiff by the path's extension,
// atomically.
void WriteImage(const std::filesystem::path& path, const cv::Mat& bgr, int jpeg_quality = 95);
// The bytes WriteImage would write, with the same checks (`path` gives the format).
std::vector<unsigned char> EncodeImage(const std::filesystem::path& path, const cv::Mat& bgr, int jpeg_quality = 95);

// Regular files ending in .jpg .jpeg .png .tif .tiff (any case), not starting with '.',
// sorted by file name. Throws InputError if dir is missing, unreadable or holds no image.
std::vector<std::filesystem::path> ListImages(const std::filesystem::path& dir);

}  // namespace panicle3d
