#include "panicle3d/batch/child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "panicle3d/core/error.h"
#include "panicle3d/core/interrupt.h"

namespace panicle3d::batch {

pid_t StartChild(const std::vector<std::string>& argv, const std::filesystem::path& log_path, int inherit_fd) {
  // Everything the child needs is prepared before fork: after it, only async-signal-safe
  // calls are allowed.
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int log = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log < 0) ThrowInputError("{}: cannot create the log file ({})", log_path.string(), std::strerror(errno));
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(log);
    ThrowInternalError("fork failed: {}", std::strerror(errno));
  }
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the batch died before prctl took effect
    ::dup2(log, STDOUT_FILENO);
    ::dup2(log, STDERR_FILENO);
    if (inherit_fd >= 0) ::fcntl(inherit_fd, F_SETFD, 0);
    ::execv(args[0], args.data());
    const char message[] = "panicle3d: error: cannot execute the panicle3d binary for this plant\n";
    [[maybe_unused]] const auto written = ::write(STDERR_FILENO, message, sizeof(message) - 1);
    ::_exit(127);
  }
  ::close(log);
  return pid;
}

ChildExit WaitForAnyChild() {
  ChildExit exit;
  int status = 0;
  rusage usage{};
  pid_t pid;
  do {
    pid = ::wait4(-1, &status, 0, &usage);
  } while (pid < 0 && errno == EINTR && InterruptSignal() == 0);
  if (pid < 0 && errno == EINTR) return exit;  // pid -1: interrupted, the caller stops
  if (pid < 0) ThrowInternalError("wait4 failed: {}", std::strerror(errno));
  exit.pid = pid;
  if (WIFEXITED(status)) exit.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) exit.signal = WTERMSIG(status);
  exit.max_rss_kb = usage.ru_maxrss;
  return exit;
}

std::string LastErrorLine(const std::filesystem::path& log_path) {
  std::ifstream in(log_path);
  std::string line, last;
  const std::string prefix = "panicle3d: error: ";
  while (std::getline(in, line)) {
    const auto at = line.find(prefix);
    if (at != std::string::npos) last = line.substr(at + prefix.size());
  }
  return last;
}

}  // namespace panicle3d::batch
