#include "panicle3d/core/interrupt.h"

#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "panicle3d/core/json_text.h"
#include "panicle3d/core/progress.h"
#include "panicle3d/core/staging_directory.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;

// In a child process (the signal flag is process-wide): after SIGINT the next progress
// report throws Interrupted even when quiet, the stage unwinds and its staging folder is
// gone; a second SIGINT would end the process (SIG_DFL restored).
void InterruptAStage(const fs::path& out) {
  InstallInterruptHandler();
  StderrProgress progress(/*quiet=*/true);
  const ProgressCallback report = progress.AsCallback();
  try {
    StagingDirectory staging(out, false);
    report("stage", 1, 10);  // no signal yet: a plain report
    ::raise(SIGINT);
    report("stage", 2, 10);
    std::_Exit(10);  // not interrupted
  } catch (const Interrupted& e) {
    if (e.signal_number() != SIGINT) std::_Exit(11);
  }
  struct sigaction now {};
  ::sigaction(SIGINT, nullptr, &now);
  if (now.sa_handler != SIG_DFL) std::_Exit(12);
  for (const auto& entry : fs::directory_iterator(out.parent_path())) {
    if (entry.path().filename().string().find(".partial-") != std::string::npos) std::_Exit(13);
  }
  std::_Exit(0);
}

TEST(CoreInterrupt, SigintStopsTheNextProgressReportAndTheStagingFolderIsRemoved) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");  // the test binary has TBB threads by now
  testing::ScratchDir dir;
  EXPECT_EXIT(InterruptAStage(dir / "out"), ::testing::ExitedWithCode(0), "");
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(CoreJsonText, InvalidUtf8InAFileNameIsReplacedNotThrown) {
  nlohmann::json report;
  report["view"] = std::string("view_\xff\xfe" "2.jpg");
  std::string text;
  ASSERT_NO_THROW(text = JsonText(report));
  EXPECT_EQ(text, "{\n  \"view\": \"view_\xef\xbf\xbd\xef\xbf\xbd" "2.jpg\"\n}\n");
  EXPECT_EQ(JsonText(report, -1), "{\"view\":\"view_\xef\xbf\xbd\xef\xbf\xbd" "2.jpg\"}");
}

}  // namespace
}  // namespace panicle3d
