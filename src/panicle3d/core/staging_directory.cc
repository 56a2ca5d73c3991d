#include "panicle3d/core/staging_directory.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <string>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/interrupt.h"

namespace panicle3d {
namespace fs = std::filesystem;

namespace {

fs::path Resolved(const fs::path& path) {
  std::error_code ec;
  fs::path resolved = fs::weakly_canonical(fs::absolute(path), ec);
  if (ec) resolved = fs::absolute(path).lexically_normal();
  if (resolved.filename().empty()) resolved = resolved.parent_path();
  return resolved;
}

// Where a folder output that replaces `path` as a whole lands: its parent with symlinks
// resolved and its own name as given, since a rename replaces a symlink there, not what
// it points to. "." and ".." as the last name are resolved.
fs::path ResolvedOutput(const fs::path& path) {
  fs::path absolute = fs::absolute(path);
  if (absolute.filename().empty()) absolute = absolute.parent_path();  // trailing slash
  const fs::path name = absolute.filename();
  if (name == "." || name == "..") return Resolved(absolute);
  return Resolved(absolute.parent_path()) / name;
}

bool IsWithin(const fs::path& inner, const fs::path& outer) {
  auto a = inner.begin(), b = outer.begin();
  for (; b != outer.end(); ++a, ++b) {
    if (a == inner.end() || *a != *b) return false;
  }
  return true;
}

// `<name>.partial-<pid>` / `<name>.old-<pid>` beside `destination` whose process is gone
// (on this host: a pid is only known to be dead in this pid namespace). An `.old-` copy
// with no `destination` is the previous output of a process that died between Commit's
// two renames: it is put back, not removed.
void RemoveAbandonedSiblings(const fs::path& destination) {
  const std::string name = destination.filename().string();
  std::error_code ec;
  for (fs::directory_iterator it(destination.parent_path(), ec), end; !ec && it != end; it.increment(ec)) {
    const std::string entry = it->path().filename().string();
    for (const std::string marker : {".partial-", ".old-"}) {
      const std::string prefix = name + marker;
      if (entry.size() <= prefix.size() || entry.compare(0, prefix.size(), prefix) != 0) continue;
      const std::string pid_text = entry.substr(prefix.size());
      if (pid_text.find_first_not_of("0123456789") != std::string::npos || pid_text.size() > 9) continue;
      const pid_t pid = pid_t(std::stol(pid_text));
      if (pid <= 0 || pid == getpid() || ::kill(pid, 0) == 0 || errno != ESRCH) continue;
      std::error_code ignored;
      if (marker == ".old-" && !fs::exists(destination, ignored)) {
        fs::rename(it->path(), destination, ignored);
      } else {
        fs::remove_all(it->path(), ignored);
      }
    }
  }
}

}  // namespace

void CheckOutputSparesInputs(const fs::path& out, const std::vector<fs::path>& inputs, bool whole_folder,
                             const std::string& option) {
  if (out.empty()) return;
  // Files written into a folder follow a symlink to it; a replaced folder does not.
  const fs::path resolved_out = whole_folder ? ResolvedOutput(out) : Resolved(out);
  for (const fs::path& input : inputs) {
    if (input.empty()) continue;
    const fs::path resolved_input = Resolved(input);
    if (resolved_input == resolved_out) {
      ThrowInputError("{} {}: is also an input of this command; choose another output folder", option, out.string());
    }
    if (whole_folder && IsWithin(resolved_input, resolved_out)) {
      ThrowInputError("{} {}: holds the input {}, which replacing the folder would delete; choose an output folder "
                      "outside the inputs",
                      option, out.string(), input.string());
    }
  }
}

void StagingDirectory::CheckDestination(const fs::path& destination, bool overwrite,
                                        const std::vector<fs::path>& inputs, const std::string& option) {
  if (destination.empty()) ThrowInputError("{}: give an output folder", option);
  const fs::path resolved = ResolvedOutput(destination);
  CheckOutputSparesInputs(destination, inputs, true, option);
  EnsureWritableDirectory(resolved.parent_path(), option);
  const std::size_t limit = MaxNameLength(resolved.parent_path());
  if (resolved.filename().string().size() + 24 > limit) {  // room for ".partial-<pid>"
    ThrowInputError("{} {}: folder name too long ({} characters, at most {} here); choose a shorter name", option,
                    destination.string(), resolved.filename().string().size(), limit - 24);
  }
  if (fs::exists(resolved) && !fs::is_directory(resolved)) {
    ThrowInputError("{} {}: exists and is not a folder; choose another path", option, resolved.string());
  }
  if (fs::exists(resolved) && !overwrite && !fs::is_empty(resolved)) {
    ThrowInputError("{} {}: already exists and is not empty; remove it, choose another folder or pass `overwrite`",
                    option, resolved.string());
  }
}

StagingDirectory::StagingDirectory(const fs::path& destination, bool overwrite, const std::vector<fs::path>& inputs,
                                   const std::string& option)
    : overwrite_(overwrite), option_(option) {
  CheckDestination(destination, overwrite, inputs, option);
  destination_ = ResolvedOutput(destination);  // the very path CheckDestination checked
  RemoveAbandonedSiblings(destination_);
  path_ = destination_.parent_path() / (destination_.filename().string() + ".partial-" + std::to_string(getpid()));
  std::error_code ignored;
  fs::remove_all(path_, ignored);
  fs::create_directories(path_);
}

StagingDirectory::~StagingDirectory() {
  if (!committed_) {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
}

void StagingDirectory::Commit() {
  ThrowIfInterrupted();  // a signal after the last progress report must not publish the output
  std::error_code error;
  fs::path old;
  if (fs::exists(destination_)) {
    if (!overwrite_ && !fs::is_empty(destination_)) {
      ThrowInputError("{} {}: already exists and is not empty; remove it, choose another folder or pass `overwrite`",
                      option_, destination_.string());
    }
    old = destination_;
    old += ".old-" + std::to_string(getpid());
    fs::rename(destination_, old, error);
    if (error) ThrowInputError("{} {}: cannot replace it ({})", option_, destination_.string(), error.message());
  }
  fs::rename(path_, destination_, error);
  if (error) {
    std::error_code ignored;
    if (!old.empty()) fs::rename(old, destination_, ignored);  // put the previous output back
    ThrowInternalError("cannot move {} to {}: {}", path_.string(), destination_.string(), error.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, error);
}

OutputFolder::OutputFolder(const fs::path& dir, const std::vector<fs::path>& inputs, const std::string& option)
    : dir_(dir) {
  CheckOutputSparesInputs(dir, inputs, false, option);
  if (!dir.empty()) {
    std::error_code ec;
    for (fs::path p = fs::absolute(dir).lexically_normal(); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
      created_ = p;
      if (p == p.parent_path()) break;
    }
  }
  try {
    EnsureWritableDirectory(dir, option);
  } catch (...) {
    std::error_code ignored;
    if (!created_.empty()) fs::remove_all(created_, ignored);
    throw;
  }
}

OutputFolder::~OutputFolder() {
  if (committed_) return;
  std::error_code ignored;
  if (!created_.empty()) {
    fs::remove_all(created_, ignored);
    return;
  }
  for (const fs::path& file : files_) fs::remove(file, ignored);
}

fs::path OutputFolder::Track(const std::string& name) {
  fs::path file = dir_ / name;
  const std::lock_guard<std::mutex> lock(mutex_);
  files_.push_back(file);
  return file;
}

}  // namespace panicle3d
