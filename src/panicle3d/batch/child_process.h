#pragma once
// Child processes for the batch: started with stdout and stderr in a log file, killed by
// the kernel if the batch dies (so no orphan keeps writing into OUT), reaped with their
// own resource usage.
#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace panicle3d::batch {

struct ChildExit {
  pid_t pid = -1;
  int exit_code = -1;   // when exited normally
  int signal = 0;       // when killed by a signal
  long max_rss_kb = 0;  // the child's peak resident memory
};

// Starts argv[0] (a path) with argv. Descriptors are not inherited (they are opened
// close-on-exec) except `inherit_fd` when >= 0, e.g. the plant's lock, which then lasts
// as long as the child. Throws InternalError if fork fails.
pid_t StartChild(const std::vector<std::string>& argv, const std::filesystem::path& log_path, int inherit_fd = -1);

// Blocks until one child of this process ends, or returns pid -1 when SIGINT / SIGTERM
// arrived (core/interrupt.h).
ChildExit WaitForAnyChild();

// Last line of the log that carries panicle3d's "error:" prefix, without it; empty if none.
std::string LastErrorLine(const std::filesystem::path& log_path);

}  // namespace panicle3d::batch
