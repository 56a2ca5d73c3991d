#pragma once
// A command's output folder is built as a sibling `<out>.partial-<pid>` and renamed into
// place only when complete, so an interrupted or failed run never leaves a half-written
// output folder (and an existing one survives a failure).
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace panicle3d {

// Throws InputError naming `option` when the output folder `out` is one of `inputs` (files
// or folders; empty paths are skipped), or, with `whole_folder` (an output that replaces
// the folder, as StagingDirectory with --overwrite does), when it holds one: either would
// overwrite or delete what the command reads.
void CheckOutputSparesInputs(const std::filesystem::path& out, const std::vector<std::filesystem::path>& inputs,
                             bool whole_folder, const std::string& option = "`out`");

class StagingDirectory {
 public:
  // Checks that `destination`'s parent is writable, that `destination` is absent or empty
  // unless `overwrite`, and that it neither is nor holds one of `inputs`; throws InputError
  // naming `option` otherwise. Removes staging and replaced folders that interrupted runs
  // (processes no longer alive) left beside `destination`, then creates the staging folder.
  StagingDirectory(const std::filesystem::path& destination, bool overwrite,
                   const std::vector<std::filesystem::path>& inputs = {}, const std::string& option = "`out`");
  ~StagingDirectory();
  StagingDirectory(const StagingDirectory&) = delete;
  StagingDirectory& operator=(const StagingDirectory&) = delete;

  // The constructor's checks alone (creating at most --out's missing parent folders, as the
  // constructor would): for commands that refuse a bad --out before their work.
  static void CheckDestination(const std::filesystem::path& destination, bool overwrite,
                               const std::vector<std::filesystem::path>& inputs = {},
                               const std::string& option = "`out`");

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

// For stages that write one file per view into a folder the user may already keep other
// files in (masks <stem>.png, overlays), where a staging folder would refuse a non-empty
// --out: creates the folder (and parents) like EnsureWritableDirectory and, unless
// Commit() is called, undoes the run's output on destruction. A folder this object
// created is removed (from the outermost parent it created); in a folder that existed,
// the files registered with Track() are removed. An existing file replaced by a failed
// run cannot be restored, but nothing half-written is left.
class OutputFolder {
 public:
  // Throws InputError when `dir` is one of `inputs` (CheckOutputSparesInputs): the files
  // written would land among, or over, what the command reads.
  OutputFolder(const std::filesystem::path& dir, const std::vector<std::filesystem::path>& inputs = {},
               const std::string& option = "`out`");
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  // `name` inside the folder, registered for removal on failure (thread-safe).
  std::filesystem::path Track(const std::string& name);
  void Commit() { committed_ = true; }

 private:
  std::filesystem::path dir_;
  std::filesystem::path created_;  // outermost folder created here, or empty
  std::mutex mutex_;
  std::vector<std::filesystem::path> files_;
  bool committed_ = false;
};

}  // namespace panicle3d
