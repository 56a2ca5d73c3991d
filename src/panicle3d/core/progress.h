#pragma once
// Long stages report progress through a callback so the library never prints; the CLI
// plugs in StderrProgress, tests plug in nothing or a recorder.
#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string>

#include "panicle3d/core/interrupt.h"

namespace panicle3d {

// Called with the stage name, units done and units in total. May be called from worker
// threads; implementations must be thread-safe. An empty function means "no report". A
// callback stops the stage by throwing, or by RequestStop (core/interrupt.h).
using ProgressCallback = std::function<void(const std::string& stage, std::size_t done, std::size_t total)>;

// Every stage reports through this, which is also where a stop request stops it.
inline void ReportProgress(const ProgressCallback& callback, const std::string& stage, std::size_t done,
                           std::size_t total) {
  ThrowIfInterrupted();
  if (callback) callback(stage, done, total);
  ThrowIfInterrupted();
}

// Draws "stage  done/total  pct  elapsed  ETA" on stderr, redrawn in place at most 5
// times a second. Silent when stderr is not a terminal or when quiet is set, except
// that a stage's completion line is printed when stderr is not a terminal and not quiet,
// so logs of batch runs still show each finished stage.
class StderrProgress {
 public:
  explicit StderrProgress(bool quiet);
  void operator()(const std::string& stage, std::size_t done, std::size_t total);
  ProgressCallback AsCallback();

 private:
  bool quiet_;
  bool is_terminal_;
  std::mutex mutex_;
  std::string stage_;
  std::chrono::steady_clock::time_point stage_start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace panicle3d
