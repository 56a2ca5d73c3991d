#include "panicle3d/pipeline/peak_rss.h"

#include <fstream>
#include <sstream>
#include <string>

namespace panicle3d::pipeline {

std::uint64_t PeakRssBytes() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream fields(line.substr(6));
      std::uint64_t kib = 0;
      fields >> kib;
      return kib * 1024;
    }
  }
  return 0;
}

}  // namespace panicle3d::pipeline
