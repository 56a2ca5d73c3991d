#pragma once
// Static charts as inline SVG, written here so a report needs no charting library: a
// bar per stage, and a histogram per trait.
#include <string>
#include <utility>
#include <vector>

namespace panicle3d::report {

// One horizontal bar per (label, value), labelled with the value and `unit`.
std::string BarChartSvg(const std::vector<std::pair<std::string, double>>& bars, const std::string& unit);

// A histogram of the finite `values` in equal bins over their range (sqrt(n) + 2 of them,
// 4 to 20), titled; a note instead of bars when none is finite.
std::string HistogramSvg(const std::string& title, const std::vector<double>& values);

}  // namespace panicle3d::report
