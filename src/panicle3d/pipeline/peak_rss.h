#pragma once
// Peak resident set size of this process (VmHWM of /proc/self/status), for report.json
// and the benchmarks; 0 where /proc is unavailable.
#include <cstdint>

namespace panicle3d::pipeline {

std::uint64_t PeakRssBytes();

}  // namespace panicle3d::pipeline
