#pragma once
// Failures are exceptions so that no stage can "log and carry on": the CLI maps
// InputError to exit code 1 (the user can fix it) and anything else to exit code 2.
#include <cerrno>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace panicle3d {

// Bad input or usage: a missing/corrupt file, an absurd option value. The message
// is one line that names the file or option and says what to do.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A broken invariant inside panicle3d (a bug), or an environment failure such as
// a full disk.
class InternalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A full disk, an exceeded quota or an I/O error: the environment failed (exit 2), not the
// user's choice of path (exit 1).
inline bool IsDiskFailure(int error_number) {
  return error_number == ENOSPC || error_number == EDQUOT || error_number == EIO;
}

template <typename... Args>
[[noreturn]] void ThrowInputError(fmt::format_string<Args...> format, Args&&... args) {
  throw InputError(fmt::format(format, std::forward<Args>(args)...));
}

template <typename... Args>
[[noreturn]] void ThrowInternalError(fmt::format_string<Args...> format, Args&&... args) {
  throw InternalError(fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace panicle3d
