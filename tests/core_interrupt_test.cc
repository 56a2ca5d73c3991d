#include "panicle3d/core/interrupt.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>

#include <gtest/gtest.h>

#include "panicle3d/core/json_text.h"
#include "panicle3d/core/progress.h"
#include "panicle3d/core/staging_directory.h"
#include "panicle3d/pipeline/reconstruct.h"
#include "simulation_cache.h"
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
    ReportProgress(report, "stage", 1, 10);  // no signal yet: a plain report
    ::raise(SIGINT);
    ReportProgress(report, "stage", 2, 10);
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

// A library caller cancels through its own progress callback, with no signal and no CLI:
// the stage stops at once and leaves no output folder behind.
TEST(CoreInterrupt, ACallersOwnCallbackCancelsAStage) {
  simulation::SimulateOptions sim;
  sim.views = 6;
  sim.rig.width = 300;
  sim.rig.height = 200;
  sim.plant.min_tillers = 2;
  sim.plant.max_tillers = 2;
  sim.write_truth_voxels = false;
  const fs::path plant = testing::CachedSimulation(sim, "interrupt");
  testing::ScratchDir dir;
  pipeline::ReconstructCommandOptions o;
  o.reconstruct.images_dir = plant / "images";
  o.reconstruct.rig_path = plant / "truth" / "rig.yml";
  o.reconstruct.views.timestamps = plant / "timestamps.txt";
  o.reconstruct.sfs.grid.dims = {100, 100, 110};
  o.reconstruct.sfs.grid.origin_mm = {-200, -200, 0};
  o.reconstruct.sfs.grid.voxel_mm = 4;
  o.out_dir = dir / "out";
  std::vector<std::string> seen;
  std::mutex mutex;
  const ProgressCallback cancel_in_sfs = [&](const std::string& stage, std::size_t, std::size_t) {
    std::lock_guard<std::mutex> lock(mutex);
    seen.push_back(stage);
    if (stage == "sfs") RequestStop(SIGINT);
  };
  EXPECT_THROW(pipeline::ReconstructAndWrite(o, cancel_in_sfs), Interrupted);
  ClearStopRequest();
  EXPECT_EQ(std::count(seen.begin(), seen.end(), "sfs"), 1) << "the stop takes effect at the report that asked";
  EXPECT_EQ(std::count(seen.begin(), seen.end(), "ssrm"), 0);
  EXPECT_FALSE(fs::exists(dir / "out"));
  for (const auto& entry : fs::directory_iterator(dir.path())) ADD_FAILURE() << "left behind: " << entry.path();
  // The same call without a stop request completes.
  EXPECT_NO_THROW(pipeline::ReconstructAndWrite(o));
  EXPECT_TRUE(fs::exists(dir / "out" / "SRM.ply"));
}

TEST(CoreJsonText, InvalidUtf8InAFileNameIsReplacedNotThrown) {
  nlohmann::json report;
  report["view"] = std::string("view_\xff\xfe"
                               "2.jpg");
  std::string text;
  ASSERT_NO_THROW(text = JsonText(report));
  EXPECT_EQ(text, "{\n  \"view\": \"view_\xef\xbf\xbd\xef\xbf\xbd"
                  "2.jpg\"\n}\n");
  EXPECT_EQ(JsonText(report, -1), "{\"view\":\"view_\xef\xbf\xbd\xef\xbf\xbd"
                                  "2.jpg\"}");
}

}  // namespace
}  // namespace panicle3d
