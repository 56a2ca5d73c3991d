// libFuzzer target for ReadPly (ascii and binary_little_endian point clouds).
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const panicle3d::fuzz::ScratchFile file(".ply");
  panicle3d::fuzz::Run(panicle3d::fuzz::ReadPlyChecked, file.Write(data, size));
  return 0;
}
