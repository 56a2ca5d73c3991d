#include "panicle3d/core/image_io.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/jpeg_decode.h"
#include "panicle3d/core/png_decode.h"

namespace panicle3d {
namespace fs = std::filesystem;

namespace {

std::string LowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool IsImageExtension(const std::string& ext) {
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".tif" || ext == ".tiff";
}

std::vector<unsigned char> ReadFileBytes(const fs::path& path, const char* what) {
  const std::string source = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) ThrowInputError("{}: {} not found; check the path", source, what);
  if (!fs::is_regular_file(path, ec)) ThrowInputError("{}: is not a file; give an image file", source);
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) ThrowInputError("{}: cannot open the {}; check its permissions", source, what);
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) ThrowInputError("{}: read error; check the disk or copy the {} again", source, what);
  return bytes;
}

bool IsJpeg(const std::vector<unsigned char>& bytes) {
  return bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
}

[[noreturn]] void ThrowCannotDecode(const fs::path& path, const std::string& reason) {
  ThrowInputError("{}: cannot decode the image ({}); re-export or remove it", path.string(), reason);
}

cv::Mat ReadPng(const fs::path& path, const std::vector<unsigned char>& bytes) {
  PngDecodeResult decoded = DecodePngBgr(bytes);
  if (decoded.image.empty()) ThrowCannotDecode(path, "corrupt PNG: " + decoded.error);
  return decoded.image;
}

// The PNG mask as ReadMask checks it: 8-bit single channel, or the file's own type named.
cv::Mat ReadPngMask(const fs::path& path, const std::vector<unsigned char>& bytes) {
  PngDecodeResult decoded = DecodePngMask(bytes);
  if (!decoded.error.empty()) {
    ThrowInputError("{}: cannot decode the mask (corrupt PNG: {}); re-export it as 8-bit single-channel PNG",
                    path.string(), decoded.error);
  }
  if (decoded.channels != 1) {
    ThrowInputError("{}: mask has {} channels; save it as 8-bit single-channel (greyscale) PNG", path.string(),
                    decoded.channels);
  }
  if (decoded.image.empty()) {
    ThrowInputError("{}: mask is not 8-bit; save it as 8-bit single-channel PNG with 0 and 255", path.string());
  }
  return decoded.image;
}

cv::Mat ReadJpeg(const fs::path& path, const std::vector<unsigned char>& bytes, int reduction,
                 CorruptImageLog* accept_corrupt) {
  JpegDecodeResult decoded = DecodeJpeg(bytes, reduction);
  if (decoded.bgr.empty()) ThrowCannotDecode(path, "corrupt JPEG: " + decoded.error);
  if (!decoded.corrupt_data.empty()) {
    const std::string what = decoded.corrupt_data.front();
    if (!accept_corrupt) {
      ThrowInputError(
          "{}: corrupt or truncated JPEG data ({}), which decodes as garbage; copy the file from the camera "
          "again, remove it, or accept it with `allow_corrupt_images`",
          path.string(), what);
    }
    accept_corrupt->Add(fmt::format("{}: corrupt or truncated JPEG data ({}); used as decoded", path.string(), what));
  }
  return decoded.bgr;
}

cv::Mat Decode(const std::vector<unsigned char>& bytes, int flags) {
  try {
    return cv::imdecode(bytes, flags);
  } catch (const cv::Exception&) {
    return {};  // a decoder that throws on garbage is just another undecodable file
  }
}

}  // namespace

void CorruptImageLog::Add(const std::string& line) {
  const std::lock_guard<std::mutex> lock(mutex_);
  lines_.push_back(line);
}

std::vector<std::string> CorruptImageLog::Lines() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> sorted = lines_;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  return sorted;
}

cv::Mat ReadImage(const fs::path& path, int reduction, CorruptImageLog* accept_corrupt) {
  if (reduction != 1 && reduction != 2 && reduction != 4 && reduction != 8) {
    ThrowInputError("{}: image reduction {} is not 1, 2, 4 or 8; choose one of those", path.string(), reduction);
  }
  const std::vector<unsigned char> bytes = ReadFileBytes(path, "image");
  if (bytes.empty()) ThrowCannotDecode(path, "the file is empty");
  cv::Mat image;
  if (IsJpeg(bytes)) {
    image = ReadJpeg(path, bytes, reduction, accept_corrupt);
  } else {
    image = IsPng(bytes) ? ReadPng(path, bytes) : Decode(bytes, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
    if (image.empty()) ThrowCannotDecode(path, "not a readable JPEG, PNG or TIFF");
    if (reduction > 1) {
      // Same rounding as libjpeg's scaled decode, so a view's size does not depend on
      // its format.
      const cv::Size reduced = ReducedImageSize(image.size(), reduction);
      cv::Mat resized;
      cv::resize(image, resized, reduced, 0, 0, cv::INTER_AREA);
      image = resized;
    }
  }
  if (image.type() != CV_8UC3) ThrowCannotDecode(path, "decoder returned an unexpected pixel type");
  return image;
}

cv::Mat ReadMask(const fs::path& path, cv::Size expected_size) {
  const std::string source = path.string();
  const std::vector<unsigned char> bytes = ReadFileBytes(path, "mask");
  if (bytes.empty()) ThrowInputError("{}: mask file is empty; re-export it as 8-bit PNG", source);
  cv::Mat mask = IsPng(bytes) ? ReadPngMask(path, bytes) : Decode(bytes, cv::IMREAD_UNCHANGED);
  if (mask.empty()) {
    ThrowInputError("{}: cannot decode the mask; re-export it as 8-bit single-channel PNG", source);
  }
  if (mask.channels() != 1) {
    ThrowInputError("{}: mask has {} channels; save it as 8-bit single-channel (greyscale) PNG", source,
                    mask.channels());
  }
  if (mask.depth() != CV_8U) {
    ThrowInputError("{}: mask is not 8-bit; save it as 8-bit single-channel PNG with 0 and 255", source);
  }
  if (!expected_size.empty() && mask.size() != expected_size) {
    ThrowInputError("{}: mask is {}x{} but {}x{} is expected (its view's size); masks must have the views' size",
                    source, mask.cols, mask.rows, expected_size.width, expected_size.height);
  }
  for (int y = 0; y < mask.rows; ++y) {
    unsigned char* row = mask.ptr<unsigned char>(y);
    for (int x = 0; x < mask.cols; ++x) {
      const unsigned char v = row[x];
      if (v == 1) {
        row[x] = 255;
      } else if (v != 0 && v != 255) {
        // Typically an anti-aliased or JPEG-compressed mask: guessing a threshold would
        // silently move the silhouette.
        ThrowInputError("{}: mask has value {} at pixel ({}, {}); use 0 = background and 255 (or "
                        "1) = foreground, without anti-aliasing",
                        source, v, x, y);
      }
    }
  }
  return mask;
}

void WriteMask(const fs::path& path, const cv::Mat& mask) {
  const std::string source = path.string();
  if (LowerExtension(path) != ".png") {
    ThrowInputError("{}: masks are written as PNG; give a .png file name", source);
  }
  if (mask.empty() || mask.type() != CV_8UC1) {
    ThrowInputError("{}: mask to write must be a non-empty 8-bit single-channel image", source);
  }
  cv::Mat binary;
  cv::compare(mask, 0, binary, cv::CMP_NE);  // non-zero -> 255
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", binary, png)) {
    ThrowInternalError("{}: PNG encoding of the mask failed", source);
  }
  WriteBytesAtomically(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

std::vector<unsigned char> EncodeImage(const fs::path& path, const cv::Mat& bgr, int jpeg_quality) {
  const std::string source = path.string();
  const std::string ext = LowerExtension(path);
  if (!IsImageExtension(ext)) {
    ThrowInputError("{}: unknown image extension; use .jpg, .jpeg, .png, .tif or .tiff", source);
  }
  if (bgr.empty() || (bgr.type() != CV_8UC3 && bgr.type() != CV_8UC1)) {
    ThrowInputError("{}: image to write must be a non-empty 8-bit BGR or grey image", source);
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    ThrowInputError("{}: JPEG quality {} must be between 1 and 100", source, jpeg_quality);
  }
  // Encoding in memory sidesteps imwrite choosing the codec from the temp file's name.
  std::vector<unsigned char> encoded;
  bool ok = false;
  try {
    ok = cv::imencode(ext, bgr, encoded, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality});
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) ThrowInternalError("{}: encoding the image as {} failed", source, ext);
  return encoded;
}

void WriteImage(const fs::path& path, const cv::Mat& bgr, int jpeg_quality) {
  const std::vector<unsigned char> encoded = EncodeImage(path, bgr, jpeg_quality);
  WriteBytesAtomically(path, std::string_view(reinterpret_cast<const char*>(encoded.data()), encoded.size()));
}

std::vector<fs::path> ListImages(const fs::path& dir) {
  const std::string source = dir.string();
  std::error_code ec;
  if (!fs::exists(dir, ec)) ThrowInputError("{}: image folder not found; check the path", source);
  if (!fs::is_directory(dir, ec)) ThrowInputError("{}: is not a folder; give the folder of images", source);
  std::vector<fs::path> images;
  fs::directory_iterator it(dir, ec);
  if (ec) ThrowInputError("{}: cannot list the folder ({}); check its permissions", source, ec.message());
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    if (ec) break;
    const fs::path& path = it->path();
    const std::string name = path.filename().string();
    // Dot files are hidden metadata (e.g. macOS "._IMG_0001.jpg"), not views.
    if (name.empty() || name[0] == '.') continue;
    if (!IsImageExtension(LowerExtension(path))) continue;
    std::error_code type_error;
    if (!fs::is_regular_file(path, type_error)) continue;
    images.push_back(path);
  }
  if (ec) ThrowInputError("{}: cannot list the folder ({}); check its permissions", source, ec.message());
  if (images.empty()) {
    ThrowInputError("{}: holds no image (.jpg .jpeg .png .tif .tiff); give the folder of a plant's views", source);
  }
  std::sort(images.begin(), images.end(),
            [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
  return images;
}

}  // namespace panicle3d
