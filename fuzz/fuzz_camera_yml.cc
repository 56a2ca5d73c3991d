// libFuzzer target for ReadCameraYaml (camera.yml, OpenCV FileStorage YAML).
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const panicle3d::fuzz::ScratchFile file(".yml");
  panicle3d::fuzz::Run(panicle3d::fuzz::ReadCameraYmlChecked, file.Write(data, size));
  return 0;
}
