#include "panicle3d/core/interrupt.h"

#include <signal.h>

#include <atomic>
#include <string>

namespace panicle3d {
namespace {

std::atomic<int> g_signal{0};

extern "C" void RecordSignal(int signal_number) {
  g_signal.store(signal_number);
  // Async-signal-safe: restores the default action, so a second signal terminates.
  ::signal(signal_number, SIG_DFL);
}

}  // namespace

Interrupted::Interrupted(int signal_number)
    : std::runtime_error(signal_number == SIGTERM ? "terminated (SIGTERM)" : "interrupted (SIGINT)"),
      signal_number_(signal_number) {}

void InstallInterruptHandler() {
  struct sigaction action {};
  action.sa_handler = RecordSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a blocking wait returns and the caller reports sooner
  for (const int signal_number : {SIGINT, SIGTERM}) {
    struct sigaction previous {};
    ::sigaction(signal_number, nullptr, &previous);
    if (previous.sa_handler != SIG_IGN) ::sigaction(signal_number, &action, nullptr);
  }
}

void RequestStop(int signal_number) { g_signal.store(signal_number); }

void ClearStopRequest() { g_signal.store(0); }

int InterruptSignal() { return g_signal.load(); }

void ThrowIfInterrupted() {
  const int signal_number = g_signal.load();
  if (signal_number != 0) throw Interrupted(signal_number);
}

}  // namespace panicle3d
