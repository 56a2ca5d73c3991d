#pragma once
// Stopping a long stage. A stop request (RequestStop: a signal handler's, or a library
// caller's, e.g. a cancel button or its own progress callback) makes the stage's next
// progress report (ReportProgress, core/progress.h) throw Interrupted, whatever callback
// the caller passed or none, so the stage unwinds like any failure and its staging
// folders and temporary files are removed instead of being left half-written. The CLI's
// SIGINT / SIGTERM handler requests the stop; a second signal ends the process at once.
#include <stdexcept>

namespace panicle3d {

class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(int signal_number);
  int signal_number() const { return signal_number_; }

 private:
  int signal_number_;
};

// Installs the SIGINT / SIGTERM handlers (the CLI's main does, once). A signal ignored at
// start (a background job of a non-interactive shell) stays ignored.
void InstallInterruptHandler();

// Asks every stage running in this process to stop at its next progress report.
// Thread-safe and async-signal-safe; `signal_number` is what Interrupted reports
// (SIGINT for a plain cancel).
void RequestStop(int signal_number);

// Forgets a stop request, for a caller that goes on after a cancelled stage.
void ClearStopRequest();

// The signal of the pending stop request (SIGINT for RequestStop(SIGINT)), or 0.
int InterruptSignal();

// Throws Interrupted when a stop was requested.
void ThrowIfInterrupted();

}  // namespace panicle3d
