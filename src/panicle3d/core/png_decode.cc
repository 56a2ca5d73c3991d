#include "panicle3d/core/png_decode.h"

#include <csetjmp>
#include <cstdio>
#include <cstring>

#include <png.h>

namespace panicle3d {
namespace {

// libpng reports a fatal error through the error function, which must not return; it
// jumps back to png_jmpbuf, set by the step that called libpng. Everything a step keeps
// across such a jump lives in this plain struct, so no C++ destructor is ever skipped.
struct Session {
  png_structp png = nullptr;
  png_infop info = nullptr;
  const unsigned char* data = nullptr;
  std::size_t size = 0, at = 0;
  char error[256] = {};
};

void RecordError(png_structp png, png_const_charp message) {
  Session* s = static_cast<Session*>(png_get_error_ptr(png));
  std::snprintf(s->error, sizeof s->error, "%s", message);
  png_longjmp(png, 1);
}

void IgnoreWarning(png_structp, png_const_charp) {}  // e.g. an ancillary chunk's CRC: the pixels are intact

void ReadFromMemory(png_structp png, png_bytep out, png_size_t count) {
  Session* s = static_cast<Session*>(png_get_io_ptr(png));
  if (count > s->size - s->at) png_error(png, "the file is truncated");
  std::memcpy(out, s->data + s->at, count);
  s->at += count;
}

// Reads the header; false on a fatal error.
bool ReadHeader(Session* s) {
  if (setjmp(png_jmpbuf(s->png))) return false;
  png_set_read_fn(s->png, s, ReadFromMemory);
  png_read_info(s->png, s->info);
  return true;
}

// The transformations OpenCV's decoder applies for 8-bit BGR (or for a grey mask).
bool SetTransforms(Session* s, bool bgr) {
  if (setjmp(png_jmpbuf(s->png))) return false;
  const int type = png_get_color_type(s->png, s->info);
  if (png_get_bit_depth(s->png, s->info) == 16) png_set_strip_16(s->png);
  if (bgr) {
    if (type & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(s->png);
    if (type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(s->png);
    if ((type & PNG_COLOR_MASK_COLOR) == 0 && png_get_bit_depth(s->png, s->info) < 8) {
      png_set_expand_gray_1_2_4_to_8(s->png);
    }
    if (type & PNG_COLOR_MASK_COLOR) {
      png_set_bgr(s->png);
    } else {
      png_set_gray_to_rgb(s->png);
    }
  } else if (png_get_bit_depth(s->png, s->info) < 8) {
    png_set_expand_gray_1_2_4_to_8(s->png);
  }
  png_set_interlace_handling(s->png);
  png_read_update_info(s->png, s->info);
  return true;
}

// Decodes every row into `rows`; false on a fatal error (bad data, CRC error, truncation).
bool ReadRows(Session* s, png_bytep* rows) {
  if (setjmp(png_jmpbuf(s->png))) return false;
  png_read_image(s->png, rows);
  png_read_end(s->png, nullptr);
  return true;
}

int FileChannels(int type) {
  switch (type) {
    case PNG_COLOR_TYPE_GRAY: return 1;
    case PNG_COLOR_TYPE_GRAY_ALPHA: return 2;
    case PNG_COLOR_TYPE_RGB_ALPHA: return 4;
    default: return 3;  // colour and palette
  }
}

PngDecodeResult Decode(const std::vector<unsigned char>& bytes, bool bgr) {
  PngDecodeResult result;
  Session s;
  s.data = bytes.data();
  s.size = bytes.size();
  s.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &s, RecordError, IgnoreWarning);
  if (s.png) s.info = png_create_info_struct(s.png);
  if (!s.png || !s.info) {
    png_destroy_read_struct(&s.png, &s.info, nullptr);
    result.error = "out of memory";
    return result;
  }
  if (ReadHeader(&s)) {
    result.channels = FileChannels(png_get_color_type(s.png, s.info));
    result.bit_depth = png_get_bit_depth(s.png, s.info);
    const bool wanted = bgr || (result.channels == 1 && result.bit_depth <= 8);
    if (wanted && SetTransforms(&s, bgr)) {
      cv::Mat image(int(png_get_image_height(s.png, s.info)), int(png_get_image_width(s.png, s.info)),
                    bgr ? CV_8UC3 : CV_8UC1);
      std::vector<png_bytep> rows(std::size_t(image.rows));
      for (int y = 0; y < image.rows; ++y) rows[std::size_t(y)] = image.ptr<png_byte>(y);
      if (ReadRows(&s, rows.data())) result.image = image;
    }
  }
  if (result.image.empty()) result.error = s.error;
  png_destroy_read_struct(&s.png, &s.info, nullptr);
  return result;
}

}  // namespace

PngDecodeResult DecodePngBgr(const std::vector<unsigned char>& bytes) { return Decode(bytes, true); }

PngDecodeResult DecodePngMask(const std::vector<unsigned char>& bytes) { return Decode(bytes, false); }

bool IsPng(const std::vector<unsigned char>& bytes) {
  return bytes.size() >= 8 && png_sig_cmp(bytes.data(), 0, 8) == 0;
}

}  // namespace panicle3d
