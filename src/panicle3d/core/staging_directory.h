#pragma once
// A command's output folder is built as a sibling `<out>.partial-<pid>` and renamed into
// place only when complete, so an interrupted or failed run never leaves a half-written
// output folder (and an existing one survives a failure).
#include <filesystem>

namespace panicle3d {

class StagingDirectory {
 public:
  // Checks that `destination`'s parent is writable and that `destination` is absent or
  // empty unless `overwrite`; throws InputError naming `option` otherwise. Creates the
  // staging folder.
  StagingDirectory(const std::filesystem::path& destination, bool overwrite, const std::string& option = "--out");
  ~StagingDirectory();
  StagingDirectory(const StagingDirectory&) = delete;
  StagingDirectory& operator=(const StagingDirectory&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // Renames the staging folder to the destination (replacing an old one when allowed).
  void Commit();

 private:
  std::filesystem::path destination_;
  std::filesystem::path path_;
  bool overwrite_;
  std::string option_;
  bool committed_ = false;
};

}  // namespace panicle3d
