// libFuzzer target for timestamps.txt and the --angles-file: both are "<file name>
// <number>" lines read by one parser, so every input goes through both readers.
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const panicle3d::fuzz::ScratchFile file(".txt");
  const auto& path = file.Write(data, size);
  panicle3d::fuzz::Run(panicle3d::fuzz::ReadTimestampsChecked, path);
  panicle3d::fuzz::Run(panicle3d::fuzz::ReadAnglesChecked, path);
  return 0;
}
