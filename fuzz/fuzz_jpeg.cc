// libFuzzer target for JPEG views: libjpeg's decode with its corrupt-data warnings
// (core/jpeg_decode.h) at two reductions, and the EXIF capture time (core/exif.h).
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const panicle3d::fuzz::ScratchFile file(".jpg");
  const auto& path = file.Write(data, size);
  panicle3d::fuzz::Run(panicle3d::fuzz::ReadImageChecked, path);
  panicle3d::fuzz::Run(panicle3d::fuzz::ReadExifChecked, path);
  return 0;
}
