#include "panicle3d/core/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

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
  WriteFileAtomically(dir_ / "a", [&](const fs::path& temp) { first = temp; std::ofstream(temp) << 1; });
  WriteFileAtomically(dir_ / "a", [&](const fs::path& temp) { second = temp; std::ofstream(temp) << 2; });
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

}  // namespace
}  // namespace panicle3d
