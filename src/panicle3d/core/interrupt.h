#pragma once
// Ctrl-C (SIGINT) and SIGTERM during a long command: the handler only records the signal;
// the next progress report (StderrProgress, which every CLI command passes to its stage)
// throws Interrupted, so the stage unwinds like any failure and its staging folders and
// temporary files are removed instead of being left half-written. A second signal ends the
// process at once.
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

// The signal that arrived since InstallInterruptHandler, or 0.
int InterruptSignal();

// Throws Interrupted when a signal has arrived since InstallInterruptHandler.
void ThrowIfInterrupted();

}  // namespace panicle3d
