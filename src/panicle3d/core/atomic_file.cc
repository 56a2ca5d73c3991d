#include "panicle3d/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <system_error>

#include <fmt/format.h>

#include "panicle3d/core/error.h"
#include "panicle3d/core/interrupt.h"

namespace panicle3d {
namespace fs = std::filesystem;

namespace {

// Process id plus a process-wide counter keeps temp names unique across concurrent runs
// writing into the same folder and across threads of one run.
std::string UniqueSuffix() {
  static std::atomic<unsigned long long> counter{0};
  return fmt::format("{}-{}", static_cast<long>(::getpid()), counter.fetch_add(1));
}

fs::path DirectoryOf(const fs::path& path) {
  const fs::path parent = path.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

// A full disk or an I/O error is an environment failure (error.h: InternalError); every
// other reason to be unable to write (permissions, read-only mount, bad path) is
// something the user fixes by choosing another place, hence InputError.
[[noreturn]] void ThrowWriteError(const fs::path& path, int error_number) {
  const std::string reason = std::strerror(error_number);
  if (IsDiskFailure(error_number)) {
    ThrowInternalError("{}: cannot write ({}); free disk space or choose another folder", path.string(), reason);
  }
  ThrowInputError("{}: cannot write ({}); choose a writable folder", path.string(), reason);
}

void RemoveQuietly(const fs::path& path) {
  std::error_code ignored;
  fs::remove(path, ignored);
}

}  // namespace

std::size_t MaxNameLength(const fs::path& dir) {
  const long name_max = ::pathconf(dir.c_str(), _PC_NAME_MAX);
  return name_max > 0 ? std::size_t(name_max) : 255;
}

void CheckWritableFile(const fs::path& path) {
  if (path.empty() || !path.has_filename()) {
    ThrowInputError("'{}': not a file path; give a file name to write", path.string());
  }
  const fs::path dir = DirectoryOf(path);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    ThrowInputError("{}: folder {} does not exist; create it or choose another output path", path.string(),
                    dir.string());
  }
  // Checked up front so the message names the folder rather than a temp file name.
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    ThrowInputError("{}: folder {} is not writable ({}); choose a writable folder", path.string(), dir.string(),
                    std::strerror(errno));
  }
  const fs::file_status status = fs::status(path, ec);
  if (fs::is_directory(status)) {
    ThrowInputError("{}: is a folder; choose a file name to write", path.string());
  }
  if (fs::exists(status) && !fs::is_regular_file(status)) {
    ThrowInputError("{}: exists and is not a regular file (a device, pipe or socket), which writing would replace; "
                    "choose a file path",
                    path.string());
  }
  // The temporary name adds ".tmp-<pid>-<counter>" (up to ~32 characters).
  const std::size_t limit = MaxNameLength(dir);
  if (path.filename().string().size() + 32 > limit) {
    ThrowInputError("{}: file name too long ({} characters, this folder allows {} with room for a temporary "
                    "suffix); choose a shorter name",
                    path.string(), path.filename().string().size(), limit - 32);
  }
}

void WriteFileAtomically(const fs::path& path, const std::function<void(const fs::path& temp_path)>& write) {
  CheckWritableFile(path);
  const fs::path dir = DirectoryOf(path);
  std::error_code ec;
  const fs::path temp = dir / (path.filename().string() + ".tmp-" + UniqueSuffix());
  try {
    write(temp);
    if (!fs::is_regular_file(temp, ec)) {
      ThrowInternalError("{}: the writer did not create its temporary file {}", path.string(), temp.string());
    }
    ThrowIfInterrupted();  // commands without progress reports (evaluate) stop here
    fs::rename(temp, path, ec);
    if (ec) {
      ThrowInputError("{}: cannot replace it with the new file ({}); check the folder's permissions", path.string(),
                      ec.message());
    }
  } catch (...) {
    RemoveQuietly(temp);
    throw;
  }
}

void WriteBytesAtomically(const fs::path& path, std::string_view bytes) {
  WriteFileAtomically(path, [&](const fs::path& temp) {
    std::FILE* file = std::fopen(temp.c_str(), "wb");
    if (file == nullptr) ThrowWriteError(path, errno);
    const std::size_t written = bytes.empty() ? 0 : std::fwrite(bytes.data(), 1, bytes.size(), file);
    const int write_errno = errno;
    // fclose flushes, so its failure (e.g. ENOSPC on the last block) counts as a write error.
    if (std::fclose(file) != 0) ThrowWriteError(path, errno);
    if (written != bytes.size()) ThrowWriteError(path, write_errno);
  });
}

void EnsureWritableDirectory(const fs::path& dir, const std::string& option_name) {
  if (dir.empty()) {
    ThrowInputError("{}: empty folder name; give a folder to write into", option_name);
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    ThrowInputError("{} {}: cannot create directory ({}); choose a writable folder", option_name, dir.string(),
                    ec.message());
  }
  if (!fs::is_directory(dir, ec)) {
    ThrowInputError("{} {}: exists but is not a directory; choose a folder", option_name, dir.string());
  }
  // access() can disagree with reality (root on a read-only mount, ACLs, network file
  // systems), so actually create a file.
  const fs::path probe = dir / (".panicle3d-write-probe-" + UniqueSuffix());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    ThrowInputError("{} {}: directory is not writable ({}); choose a writable folder", option_name, dir.string(),
                    std::strerror(errno));
  }
  ::close(fd);
  fs::remove(probe, ec);
  if (ec) {
    ThrowInputError("{} {}: cannot remove probe file {} ({}); check the folder's permissions", option_name,
                    dir.string(), probe.filename().string(), ec.message());
  }
}

}  // namespace panicle3d
