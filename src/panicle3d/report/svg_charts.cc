#include "panicle3d/report/svg_charts.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "panicle3d/report/html.h"

namespace panicle3d::report {
namespace {

// An axis value short enough for a small chart: whole numbers from 1000 up, else three
// significant digits.
std::string Tick(double v) { return std::abs(v) >= 1000 ? fmt::format("{:.0f}", v) : fmt::format("{:.3g}", v); }

}  // namespace

std::string BarChartSvg(const std::vector<std::pair<std::string, double>>& bars, const std::string& unit) {
  const int row = 22, label_width = 120, bar_width = 420, height = int(bars.size()) * row + 8;
  double top = 0;
  for (const auto& [label, value] : bars) top = std::max(top, value);
  if (!(top > 0)) top = 1;
  std::string svg =
      fmt::format(R"(<svg class="bars" width="{}" height="{}" role="img">)", label_width + bar_width + 90, height);
  for (std::size_t i = 0; i < bars.size(); ++i) {
    const int y = int(i) * row + 4;
    const double w = std::max(1.0, bar_width * bars[i].second / top);
    svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="end">{}</text>)", label_width - 6, y + 14,
                       Escape(bars[i].first));
    svg += fmt::format(R"(<rect class="bar" x="{}" y="{}" width="{:.1f}" height="{}"/>)", label_width, y, w, row - 6);
    svg += fmt::format(R"(<text x="{:.1f}" y="{}">{} {}</text>)", label_width + w + 6, y + 14,
                       Number(bars[i].second, 2), Escape(unit));
  }
  return svg + "</svg>";
}

std::string HistogramSvg(const std::string& title, const std::vector<double>& values) {
  std::vector<double> finite;
  for (const double v : values) {
    if (std::isfinite(v)) finite.push_back(v);
  }
  const int w = 300, h = 180, left = 34, bottom = 36, top_margin = 22;
  std::string svg =
      fmt::format(R"(<svg class="histogram" width="{}" height="{}" role="img" data-values="{}">)", w, h, finite.size());
  svg += fmt::format(R"(<text class="axis" x="{}" y="14" text-anchor="middle">{}</text>)", w / 2, Escape(title));
  if (finite.empty()) return svg + R"(<text x="150" y="90" text-anchor="middle">no values</text></svg>)";
  const int bins = std::clamp(int(std::ceil(std::sqrt(double(finite.size())))) + 2, 4, 20);
  const auto [lo_it, hi_it] = std::minmax_element(finite.begin(), finite.end());
  double lo = *lo_it, hi = *hi_it;
  if (!(hi > lo)) {
    lo -= 0.5;
    hi += 0.5;
  }
  if (!std::isfinite(hi - lo) || !(hi > lo)) {  // a span no double can hold, or none ±0.5 widens
    return svg + R"(<text x="150" y="90" text-anchor="middle">no spread to show</text></svg>)";
  }
  std::vector<int> counts(std::size_t(bins), 0);
  for (const double v : finite) ++counts[std::size_t(std::min(bins - 1, int((v - lo) / (hi - lo) * bins)))];
  const int most = *std::max_element(counts.begin(), counts.end());
  const double bar = double(w - left - 8) / bins, plot_h = h - bottom - top_margin;
  for (int b = 0; b < bins; ++b) {
    const double bh = plot_h * counts[std::size_t(b)] / most;
    svg += fmt::format(
        R"(<rect class="bar" x="{:.1f}" y="{:.1f}" width="{:.1f}" height="{:.1f}"><title>{}</title></rect>)",
        left + b * bar, h - bottom - bh, std::max(1.0, bar - 1), bh, counts[std::size_t(b)]);
  }
  svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="start">{}</text>)", left, h - bottom + 14, Tick(lo));
  svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="end">{}</text>)", w - 8, h - bottom + 14, Tick(hi));
  svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="end">{}</text>)", left - 4, top_margin + 8, most);
  return svg + "</svg>";
}

}  // namespace panicle3d::report
