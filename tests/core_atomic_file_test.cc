#include "panicle3d/core/atomic_file.h"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "panicle3d/core/error.h"
#include "panicle3d/core/staging_directory.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;

class CoreAtomicFileTest : public testing::ScratchTest {
 protected:
  // Names in the folder other than `keep`, to prove no temp file is left behind.
  std::vector<std::string> Leftovers(const std::string& keep = "") const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      if (entry.path().filename() != keep) names.push_back(entry.path().filename().string());
    }
    return names;
  }
};

TEST_F(CoreAtomicFileTest, WritesBytesAndLeavesNoTempFile) {
  const fs::path path = dir_ / "out.bin";
  const std::string bytes("a\0b\nc", 5);
  WriteBytesAtomically(path, bytes);
  EXPECT_EQ(Slurp(path), bytes);
  EXPECT_TRUE(Leftovers("out.bin").empty());
}

TEST_F(CoreAtomicFileTest, ReplacesAnExistingFile) {
  const fs::path path = dir_ / "out.txt";
  WriteBytesAtomically(path, "first version, longer");
  WriteBytesAtomically(path, "second");
  EXPECT_EQ(Slurp(path), "second");
  EXPECT_TRUE(Leftovers("out.txt").empty());
}

TEST_F(CoreAtomicFileTest, WritesEmptyFile) {
  const fs::path path = dir_ / "empty";
  WriteBytesAtomically(path, "");
  ASSERT_TRUE(fs::is_regular_file(path));
  EXPECT_EQ(fs::file_size(path), 0u);
}

TEST_F(CoreAtomicFileTest, TempFileIsNextToTargetWithPidInName) {
  const fs::path path = dir_ / "cloud.ply";
  fs::path seen;
  WriteFileAtomically(path, [&](const fs::path& temp) {
    seen = temp;
    std::ofstream(temp) << "x";
  });
  EXPECT_EQ(seen.parent_path(), dir_);
  const std::string prefix = "cloud.ply.tmp-" + std::to_string(::getpid()) + "-";
  EXPECT_EQ(seen.filename().string().rfind(prefix, 0), 0u) << seen;
  EXPECT_FALSE(fs::exists(seen));
  EXPECT_EQ(Slurp(path), "x");
}

TEST_F(CoreAtomicFileTest, TempNamesAreUniquePerCall) {
  fs::path first, second;
  WriteFileAtomically(dir_ / "a", [&](const fs::path& temp) {
    first = temp;
    std::ofstream(temp) << 1;
  });
  WriteFileAtomically(dir_ / "a", [&](const fs::path& temp) {
    second = temp;
    std::ofstream(temp) << 2;
  });
  EXPECT_NE(first, second);
}

TEST_F(CoreAtomicFileTest, ExceptionInWriterRemovesTempAndKeepsOldFile) {
  const fs::path path = dir_ / "keep.txt";
  WriteBytesAtomically(path, "old");
  fs::path temp_seen;
  EXPECT_THROW(WriteFileAtomically(path,
                                   [&](const fs::path& temp) {
                                     temp_seen = temp;
                                     std::ofstream(temp) << "partial";
                                     throw std::runtime_error("boom");
                                   }),
               std::runtime_error);
  EXPECT_FALSE(temp_seen.empty());
  EXPECT_FALSE(fs::exists(temp_seen));
  EXPECT_EQ(Slurp(path), "old");
  EXPECT_TRUE(Leftovers("keep.txt").empty());
}

TEST_F(CoreAtomicFileTest, MissingDirectoryIsInputError) {
  const fs::path path = dir_ / "no-such-dir" / "out.txt";
  try {
    WriteBytesAtomically(path, "x");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-dir"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

TEST_F(CoreAtomicFileTest, TargetThatIsADirectoryIsInputErrorAndLeavesNoTemp) {
  fs::create_directories(dir_ / "sub");
  EXPECT_THROW(WriteBytesAtomically(dir_ / "sub", "x"), InputError);
  EXPECT_TRUE(Leftovers("sub").empty());
}

TEST_F(CoreAtomicFileTest, WriterThatCreatesNothingIsAnError) {
  EXPECT_THROW(WriteFileAtomically(dir_ / "out", [](const fs::path&) {}), InternalError);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(CoreAtomicFileTest, EnsureWritableDirectoryCreatesNestedFoldersAndLeavesNoProbe) {
  const fs::path out = dir_ / "a" / "b" / "c";
  EnsureWritableDirectory(out, "--out");
  EXPECT_TRUE(fs::is_directory(out));
  EXPECT_TRUE(fs::is_empty(out));
  EnsureWritableDirectory(out, "--out");  // existing folder is fine
  EXPECT_TRUE(fs::is_empty(out));
}

// Runs as root in CI, where permission bits do not stop writes, so the unwritable case is
// a folder that would have to be created inside a regular file.
TEST_F(CoreAtomicFileTest, EnsureWritableDirectoryUnderAFileNamesOptionAndFolder) {
  WriteBytesAtomically(dir_ / "file", "x");
  const fs::path out = dir_ / "file" / "sub";
  try {
    EnsureWritableDirectory(out, "--out");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("--out " + out.string() + ": cannot create directory (", 0), 0u) << message;
    EXPECT_NE(message.find("choose a writable folder"), std::string::npos) << message;
  }
}

TEST_F(CoreAtomicFileTest, EnsureWritableDirectoryOnAFileIsInputError) {
  WriteBytesAtomically(dir_ / "file", "x");
  EXPECT_THROW(EnsureWritableDirectory(dir_ / "file", "--out"), InputError);
}

// A stage that fails after writing some masks leaves nothing of its own behind.
TEST_F(CoreAtomicFileTest, OutputFolderUndoesAFailedRun) {
  {
    OutputFolder out(dir_ / "new" / "masks");
    WriteBytesAtomically(out.Track("a.png"), "a");
  }
  EXPECT_FALSE(fs::exists(dir_ / "new")) << "created folders, parents included, are removed";

  fs::create_directories(dir_ / "kept");
  WriteBytesAtomically(dir_ / "kept" / "old.png", "old");
  {
    OutputFolder out(dir_ / "kept");
    WriteBytesAtomically(out.Track("a.png"), "a");
  }
  EXPECT_TRUE(fs::exists(dir_ / "kept" / "old.png")) << "files the run did not write stay";
  EXPECT_FALSE(fs::exists(dir_ / "kept" / "a.png"));

  {
    OutputFolder out(dir_ / "done");
    WriteBytesAtomically(out.Track("a.png"), "a");
    out.Commit();
  }
  EXPECT_EQ(Slurp(dir_ / "done" / "a.png"), "a");
  EXPECT_THROW(OutputFolder(dir_ / "done" / "a.png"), InputError) << "a file is not a folder";
  EXPECT_TRUE(fs::exists(dir_ / "done" / "a.png"));
}

// A rename onto a FIFO (or /dev/null, as root) would replace it with a regular file.
TEST_F(CoreAtomicFileTest, TargetThatIsNotARegularFileIsInputErrorAndStays) {
  const fs::path fifo = dir_ / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  try {
    WriteBytesAtomically(fifo, "x");
    FAIL() << "wrote over a FIFO";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_EQ(Leftovers("pipe"), std::vector<std::string>{});
}

// The temp suffix must fit in NAME_MAX, and train checks its files before hours of work.
TEST_F(CoreAtomicFileTest, NameWithoutRoomForTheTempSuffixIsInputError) {
  const long name_max = ::pathconf(dir_.c_str(), _PC_NAME_MAX);
  ASSERT_GT(name_max, 40);
  const fs::path too_long = dir_ / std::string(std::size_t(name_max) - 10, 'a');
  EXPECT_THROW(CheckWritableFile(too_long), InputError);
  EXPECT_THROW(WriteBytesAtomically(too_long, "x"), InputError);
  EXPECT_NO_THROW(CheckWritableFile(dir_ / std::string(std::size_t(name_max) - 40, 'a')));
  EXPECT_THROW(StagingDirectory(dir_ / std::string(std::size_t(name_max) - 10, 'b'), false), InputError);
  EXPECT_EQ(Leftovers(), std::vector<std::string>{});
}

TEST_F(CoreAtomicFileTest, OutputMustNotBeOrHoldAnInput) {
  fs::create_directories(dir_ / "plant" / "images");
  WriteBytesAtomically(dir_ / "plant" / "rig.yml", "x");
  const std::vector<fs::path> inputs = {dir_ / "plant" / "images", dir_ / "plant" / "rig.yml", fs::path()};
  // The same folder however spelled: trailing slash, "..", relative to the working folder.
  EXPECT_THROW(CheckOutputSparesInputs(dir_ / "plant" / "images" / "", inputs, false), InputError);
  EXPECT_THROW(CheckOutputSparesInputs(dir_ / "plant" / "x" / ".." / "images", inputs, false), InputError);
  EXPECT_THROW(CheckOutputSparesInputs(fs::relative(dir_ / "plant" / "images"), inputs, false), InputError);
  // Holding an input matters only to an output that replaces the whole folder.
  EXPECT_NO_THROW(CheckOutputSparesInputs(dir_ / "plant", inputs, false));
  EXPECT_THROW(CheckOutputSparesInputs(dir_ / "plant", inputs, true), InputError);
  EXPECT_THROW(CheckOutputSparesInputs(dir_, inputs, true), InputError);
  // Siblings and names that only share a prefix are not inside.
  EXPECT_NO_THROW(CheckOutputSparesInputs(dir_ / "plant" / "out", inputs, true));
  EXPECT_NO_THROW(CheckOutputSparesInputs(dir_ / "pla", inputs, true));
  EXPECT_NO_THROW(CheckOutputSparesInputs(dir_ / "plant" / "images2", inputs, true));
  EXPECT_THROW(StagingDirectory(dir_ / "plant", true, inputs), InputError);
  EXPECT_THROW(OutputFolder(dir_ / "plant" / "images", inputs), InputError);
  EXPECT_TRUE(fs::exists(dir_ / "plant" / "rig.yml"));
}

// Ctrl-C between two runs of the same --out left <out>.partial-<pid>: the next run removes
// it once that process is gone, and leaves a live process's staging folder alone.
TEST_F(CoreAtomicFileTest, StagingRemovesWhatDeadRunsLeftBeside) {
  // Above the kernel's largest pid no process can live (a reaped child's pid could be reused).
  std::ifstream pid_max_file("/proc/sys/kernel/pid_max");
  long pid_max = 0;
  ASSERT_TRUE(pid_max_file >> pid_max);
  const std::string dead = std::to_string(pid_max + 1), alive = std::to_string(::getppid());
  const std::vector<std::string> left = {"out.partial-" + dead, "out.old-" + dead, "out.partial-" + alive,
                                         "out.partial-x1", "outer.partial-" + dead};
  for (const std::string& name : left) {
    fs::create_directories(dir_ / name / "inner");
  }
  fs::create_directories(dir_ / "out");  // empty: the .old- copy beside it is stale
  {
    StagingDirectory staging(dir_ / "out", false);
    staging.Commit();
  }
  std::vector<std::string> names = Leftovers();
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names,
            (std::vector<std::string>{"out", "out.partial-" + alive, "out.partial-x1", "outer.partial-" + dead}));

  // A process that died between Commit's two renames left only <out>.old-<pid>: the
  // previous output is put back, not deleted.
  fs::remove_all(dir_ / "out");
  fs::create_directories(dir_ / ("out.old-" + dead));
  WriteBytesAtomically(dir_ / ("out.old-" + dead) / "SRM.ply", "previous");
  { StagingDirectory staging(dir_ / "out", false); }  // a run that fails before committing
  EXPECT_EQ(Slurp(dir_ / "out" / "SRM.ply"), "previous");
  EXPECT_FALSE(fs::exists(dir_ / ("out.old-" + dead)));
}

// A replaced folder is replaced where it is named: --out as a symlink to a folder holding
// an input replaces the link, so it is allowed; `link/..` is where the kernel takes it.
TEST_F(CoreAtomicFileTest, OutputThroughSymlinksResolvesLikeTheRename) {
  fs::create_directories(dir_ / "plant" / "images");
  fs::create_directories(dir_ / "elsewhere" / "deep");
  fs::create_directory_symlink(dir_ / "plant", dir_ / "link_to_plant");
  fs::create_directory_symlink(dir_ / "elsewhere" / "deep", dir_ / "plant" / "link");
  const std::vector<fs::path> inputs = {dir_ / "plant" / "images"};
  EXPECT_NO_THROW(CheckOutputSparesInputs(dir_ / "link_to_plant", inputs, true));
  EXPECT_THROW(CheckOutputSparesInputs(dir_ / "link_to_plant" / "images", inputs, false), InputError)
      << "files written into a folder follow the link to it";
  // plant/link/../images is elsewhere/images for the kernel, not plant/images.
  EXPECT_NO_THROW(CheckOutputSparesInputs(dir_ / "plant" / "link" / ".." / "images", inputs, true));
  EXPECT_THROW(CheckOutputSparesInputs(dir_ / "link_to_plant" / "images", inputs, true), InputError);
}

}  // namespace
}  // namespace panicle3d
