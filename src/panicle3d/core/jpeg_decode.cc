#include "panicle3d/core/jpeg_decode.h"

#include <csetjmp>
#include <cstddef>
#include <cstdio>

// jpeglib.h needs size_t and FILE declared first.
#include <jerror.h>
#include <jpeglib.h>

namespace panicle3d {
namespace {

// The warnings that mean the entropy-coded data or the file structure is damaged; the
// others (an unknown JFIF revision or Adobe transform code) are harmless.
bool IsCorruptData(int code) {
  switch (code) {
    case JWRN_BOGUS_PROGRESSION:
    case JWRN_EXTRANEOUS_DATA:
    case JWRN_HIT_MARKER:
    case JWRN_HUFF_BAD_CODE:
    case JWRN_JPEG_EOF:
    case JWRN_MUST_RESYNC:
    case JWRN_NOT_SEQUENTIAL:
    case JWRN_TOO_MUCH_DATA: return true;
    default: return false;
  }
}

// libjpeg reports a fatal error through error_exit, which must not return; it jumps back
// to the setjmp of the step that called libjpeg. Everything a step keeps across such a
// jump lives in this plain struct, so no C++ destructor is ever skipped.
struct Session {
  jpeg_decompress_struct cinfo;
  jpeg_error_mgr manager;
  std::jmp_buf on_error;
  char error[JMSG_LENGTH_MAX];
  std::vector<std::string>* corrupt_data;
};

Session* SessionOf(j_common_ptr cinfo) {
  // `manager` is reached from cinfo->err; the session holds both.
  return reinterpret_cast<Session*>(reinterpret_cast<char*>(cinfo->err) - offsetof(Session, manager));
}

[[noreturn]] void ExitToStep(j_common_ptr cinfo) {
  Session* session = SessionOf(cinfo);
  (*cinfo->err->format_message)(cinfo, session->error);
  std::longjmp(session->on_error, 1);
}

void CollectWarning(j_common_ptr cinfo, int level) {
  if (level >= 0) return;  // trace messages
  if (!IsCorruptData(cinfo->err->msg_code)) return;
  char text[JMSG_LENGTH_MAX];
  (*cinfo->err->format_message)(cinfo, text);
  // A damaged stream repeats its warning for every block it cannot read; the first few say it.
  if (SessionOf(cinfo)->corrupt_data->size() < 8) SessionOf(cinfo)->corrupt_data->push_back(text);
}

// Reads the header and fixes the output: BGR at 1/reduction. False on a fatal error.
bool Start(Session* s, const std::vector<unsigned char>& bytes, int reduction) {
  if (setjmp(s->on_error)) return false;
  jpeg_mem_src(&s->cinfo, bytes.data(), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&s->cinfo, TRUE);
  if (s->cinfo.num_components == 4) {
    std::snprintf(s->error, sizeof s->error, "CMYK JPEG; re-export it as RGB");
    return false;
  }
  s->cinfo.scale_num = 1;
  s->cinfo.scale_denom = static_cast<unsigned int>(reduction);
  s->cinfo.out_color_space = JCS_EXT_BGR;
  jpeg_start_decompress(&s->cinfo);
  return true;
}

// Decodes every scanline into `pixels` (rows of `stride` bytes). False on a fatal error.
bool Decompress(Session* s, unsigned char* pixels, std::size_t stride) {
  if (setjmp(s->on_error)) return false;
  while (s->cinfo.output_scanline < s->cinfo.output_height) {
    JSAMPROW row = pixels + std::size_t(s->cinfo.output_scanline) * stride;
    jpeg_read_scanlines(&s->cinfo, &row, 1);
  }
  jpeg_finish_decompress(&s->cinfo);
  return true;
}

}  // namespace

JpegDecodeResult DecodeJpeg(const std::vector<unsigned char>& bytes, int reduction) {
  JpegDecodeResult result;
  Session session{};
  session.cinfo.err = jpeg_std_error(&session.manager);
  session.manager.error_exit = ExitToStep;
  session.manager.emit_message = CollectWarning;
  session.corrupt_data = &result.corrupt_data;
  jpeg_create_decompress(&session.cinfo);
  if (Start(&session, bytes, reduction)) {
    cv::Mat bgr(int(session.cinfo.output_height), int(session.cinfo.output_width), CV_8UC3);
    if (Decompress(&session, bgr.data, bgr.step[0])) result.bgr = bgr;
  }
  if (result.bgr.empty()) result.error = session.error;
  jpeg_destroy_decompress(&session.cinfo);
  return result;
}

}  // namespace panicle3d
