// How fast a report.html opens and draws in headless Chromium (Debian's chromium, WebGL on
// SwiftShader): the seconds from navigation to the page's first frame, each time in a new
// browser, and the time the browser took to start. Optionally a screenshot of the page.
//   build/release/bench/bench_report --report OUT/report.html [--repeat 3]
//       [--screenshot page.png [--full-page]] [--width 1280] [--height 900]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "headless_chromium.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  CLI::App app{"open a report.html in headless Chromium and time it"};
  fs::path report, screenshot;
  int repeat = 3, width = 1280, height = 900;
  bool full_page = false;
  app.add_option("--report", report, "the report.html")->required()->check(CLI::ExistingFile);
  app.add_option("--repeat", repeat, "fresh browsers to time")->check(CLI::Range(1, 100));
  app.add_option("--screenshot", screenshot, "write a PNG of the page after the last load");
  app.add_flag("--full-page", full_page, "the screenshot shows the whole page, not the first screen");
  app.add_option("--width", width, "page width, px");
  app.add_option("--height", height, "page height, px");
  CLI11_PARSE(app, argc, argv);
  const std::string reason = panicle3d::browser::Unavailable();
  if (!reason.empty()) {
    std::fprintf(stderr, "bench_report: %s\n", reason.c_str());
    return 1;
  }
  const std::string url = "file://" + fs::absolute(report).string();
  std::vector<double> open, start;
  for (int i = 0; i < repeat; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    panicle3d::browser::HeadlessChromium page(width, height);
    start.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    open.push_back(page.Open(url, "document.body.dataset.ready === '1'", 120));
    const auto drawn = page.Evaluate("(document.getElementById('viewer') || {dataset: {}}).dataset.pointsDrawn");
    fmt::print("load {}: browser start {:.2f} s, open and draw {:.2f} s, points drawn {}, console errors {}\n", i + 1,
               start.back(), open.back(), drawn.is_null() ? "-" : drawn.get<std::string>(), page.errors().size());
    // Where the time went, in ms from navigation: the HTML read, parsed, the clouds decoded,
    // the first frame drawn (plant_report.js marks).
    const auto phases = page.Evaluate(
        "(() => { const n = performance.getEntriesByType('navigation')[0]; const m = k => "
        "(performance.getEntriesByName(k)[0] || {startTime: NaN}).startTime; return [n.responseEnd, n.domInteractive, "
        "m('p3d-start'), m('p3d-decoded'), m('p3d-drawn')].map(Math.round); })()");
    fmt::print("  ms from navigation: HTML read {}, parsed {}, script start {}, clouds decoded {}, first frame {}\n",
               phases[0].dump(), phases[1].dump(), phases[2].dump(), phases[3].dump(), phases[4].dump());
    for (const std::string& e : page.errors()) fmt::print("  error: {}\n", e);
    if (i + 1 == repeat && !screenshot.empty()) {
      const std::vector<unsigned char> png = page.Screenshot(full_page);
      std::ofstream(screenshot, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), long(png.size()));
      fmt::print("screenshot {}\n", screenshot.string());
    }
  }
  std::sort(open.begin(), open.end());
  fmt::print("{} ({:.1f} MB): open and draw median {:.2f} s, max {:.2f} s over {} loads\n", report.string(),
             double(fs::file_size(report)) / 1e6, open[open.size() / 2], open.back(), open.size());
  return 0;
}
