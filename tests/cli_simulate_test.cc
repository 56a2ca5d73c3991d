// The CLI boundary: bad input gives one line on stderr and exit code 1, and leaves no
// output behind.
#include <gtest/gtest.h>

#include "test_support.h"

namespace panicle3d {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;

int CountLines(const std::string& text) { return int(std::count(text.begin(), text.end(), '\n')); }

void ExpectOneLineError(const testing::CommandResult& r, const std::string& must_mention) {
  EXPECT_EQ(r.exit_code, 1) << r.stderr_text;
  EXPECT_EQ(CountLines(r.stderr_text), 1) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find(must_mention), std::string::npos) << r.stderr_text;
}

TEST(CliSimulate, BadArgumentsGiveAOneLineErrorAndExitCodeOne) {
  testing::ScratchDir scratch;
  const std::string out = (scratch / "out").string();
  ExpectOneLineError(RunCli("simulate --out " + out + " --views 0", scratch.path()), "--views");
  ExpectOneLineError(RunCli("simulate --out " + out + " --width -5", scratch.path()), "--width");
  ExpectOneLineError(RunCli("simulate --out " + out + " --views abc", scratch.path()), "--views");
  ExpectOneLineError(RunCli("simulate --out " + out + " --frobnicate", scratch.path()), "frobnicate");
  ExpectOneLineError(RunCli("simulate --out " + out + " --stage ripe", scratch.path()), "--stage");
  ExpectOneLineError(RunCli("simulate --out " + out + " --voxel-mm 0", scratch.path()), "voxel");
  ExpectOneLineError(RunCli("simulate --out " + out + " --grid-dims 65536,65536,65536", scratch.path()), "grid");
  ExpectOneLineError(RunCli("simulate", scratch.path()), "--out");
  ExpectOneLineError(RunCli("nonsense", scratch.path()), "nonsense");
  EXPECT_FALSE(fs::exists(scratch / "out"));
}

TEST(CliSimulate, UnwritableOutputIsAnInputError) {
  testing::ScratchDir scratch;
  std::ofstream(scratch / "file") << "x";
  // A folder below a regular file can never be created, even by root.
  ExpectOneLineError(RunCli("simulate --views 1 --width 64 --height 48 --out " + (scratch / "file" / "sub").string(),
                            scratch.path()),
                     "--out");
}

TEST(CliSimulate, RunsAndSummarises) {
  testing::ScratchDir scratch;
  const auto r = RunCli("--quiet simulate --views 2 --width 160 --height 120 --max-tillers 12 --out " +
                            (scratch / "tiny").string(),
                        scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find("truth"), std::string::npos) << r.stdout_text;
  EXPECT_TRUE(fs::exists(scratch / "tiny" / "truth" / "voxels.ply"));
  EXPECT_EQ(RunCli("--help", scratch.path()).exit_code, 0);
  // A second run into the same folder must not clobber it.
  ExpectOneLineError(RunCli("--quiet simulate --views 2 --width 160 --height 120 --out " + (scratch / "tiny").string(),
                            scratch.path()),
                     "--overwrite");
}

}  // namespace
}  // namespace panicle3d
