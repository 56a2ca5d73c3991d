#include "panicle3d/core/progress.h"

#include <unistd.h>

#include <cstdio>

#include <fmt/format.h>

namespace panicle3d {

StderrProgress::StderrProgress(bool quiet) : quiet_(quiet), is_terminal_(isatty(fileno(stderr)) != 0) {}

void StderrProgress::operator()(const std::string& stage, std::size_t done, std::size_t total) {
  if (quiet_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (stage != stage_) {
    stage_ = stage;
    stage_start_ = now;
    last_draw_ = {};
  }
  const bool finished = total > 0 && done >= total;
  if (!is_terminal_ && !finished) return;
  if (!finished && now - last_draw_ < std::chrono::milliseconds(200)) return;
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - stage_start_).count();
  const double fraction = total > 0 ? double(done) / double(total) : 0.0;
  const double eta = fraction > 0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
  const std::string line = fmt::format("{:<14} {:>7}/{:<7} {:5.1f}%  {:6.1f}s  ETA {:6.1f}s", stage, done, total,
                                       100.0 * fraction, elapsed, eta);
  if (is_terminal_) {
    std::fprintf(stderr, "\r%s%s", line.c_str(), finished ? "\n" : "");
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

ProgressCallback StderrProgress::AsCallback() {
  return [this](const std::string& stage, std::size_t done, std::size_t total) { (*this)(stage, done, total); };
}

}  // namespace panicle3d
