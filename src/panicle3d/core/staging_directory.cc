#include "panicle3d/core/staging_directory.h"

#include <unistd.h>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"

namespace panicle3d {
namespace fs = std::filesystem;

StagingDirectory::StagingDirectory(const fs::path& destination, bool overwrite, const std::string& option)
    : destination_(fs::absolute(destination).lexically_normal()), overwrite_(overwrite), option_(option) {
  if (destination.empty()) ThrowInputError("{}: give an output folder", option);
  if (destination_.filename().empty()) destination_ = destination_.parent_path();
  EnsureWritableDirectory(destination_.parent_path(), option);
  if (fs::exists(destination_) && !fs::is_directory(destination_)) {
    ThrowInputError("{} {}: exists and is not a folder; choose another path", option, destination_.string());
  }
  if (fs::exists(destination_) && !overwrite && !fs::is_empty(destination_)) {
    ThrowInputError("{} {}: already exists and is not empty; remove it, choose another folder or pass --overwrite",
                    option, destination_.string());
  }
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
  std::error_code error;
  fs::path old;
  if (fs::exists(destination_)) {
    if (!overwrite_ && !fs::is_empty(destination_)) {
      ThrowInputError("{} {}: already exists and is not empty; remove it, choose another folder or pass --overwrite",
                      option_, destination_.string());
    }
    old = destination_;
    old += ".old-" + std::to_string(getpid());
    fs::rename(destination_, old, error);
    if (error) ThrowInputError("{} {}: cannot replace it ({})", option_, destination_.string(), error.message());
  }
  fs::rename(path_, destination_, error);
  if (error) {
    ThrowInternalError("cannot move {} to {}: {}", path_.string(), destination_.string(), error.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, error);
}

OutputFolder::OutputFolder(const fs::path& dir, const std::string& option) : dir_(dir) {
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
