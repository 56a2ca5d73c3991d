// Capture times from EXIF end to end: the simulator writes its jittered times into its
// JPEGs; `panicle3d timestamps` reads them back and `--timestamps exif` carves the same
// SRM as the simulator's timestamps.txt.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "panicle3d/core/timestamps.h"
#include "simulation_cache.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;
using testing::Slurp;

constexpr double kCaptureDayMs = 1780272000000.0;  // the simulator's capture day, 2026-06-01 UTC

fs::path SmallPlant() { return testing::SmallCliPlant(); }

TEST(CliExifTimestamps, TheSimulatorsTimesComeBackFromTheImages) {
  const fs::path plant = SmallPlant();
  testing::ScratchDir scratch;
  const auto r = testing::RunCli(fmt::format("-q timestamps --images {} --out {}", (plant / "images").string(),
                                             (scratch / "t.txt").string()),
                                 scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const std::vector<TimedImage> from_exif = ReadTimestamps(scratch / "t.txt");
  const std::vector<TimedImage> written = ReadTimestamps(plant / "timestamps.txt");
  ASSERT_EQ(from_exif.size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) {
    EXPECT_EQ(from_exif[i].file_name, written[i].file_name);
    EXPECT_EQ(from_exif[i].time_ms, kCaptureDayMs + written[i].time_ms) << written[i].file_name;
  }
}

TEST(CliExifTimestamps, ReconstructFromExifEqualsReconstructFromTheFile) {
  const fs::path plant = SmallPlant();
  testing::ScratchDir scratch;
  const std::string common =
      fmt::format("-q reconstruct --images {} --rig {} --voxel-mm 4 --grid-dims 100,100,110 --grid-origin=-200,-200,0",
                  (plant / "images").string(), (plant / "truth" / "rig.yml").string());
  auto r = testing::RunCli(common + fmt::format(" --timestamps {} --out {}", (plant / "timestamps.txt").string(),
                                                (scratch / "file").string()),
                           scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  r = testing::RunCli(common + " --timestamps exif --out " + (scratch / "exif").string(), scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_EQ(Slurp(scratch / "exif" / "SRM.ply"), Slurp(scratch / "file" / "SRM.ply"));
  EXPECT_EQ(Slurp(scratch / "exif" / "SSRM.ply"), Slurp(scratch / "file" / "SSRM.ply"));
  const nlohmann::json report = nlohmann::json::parse(Slurp(scratch / "exif" / "report.json"));
  EXPECT_EQ(report.at("options").at("timestamps"), "exif") << "a source, not a file: not made absolute";
  for (const auto& input : report.at("inputs")) EXPECT_NE(input.at("option"), "timestamps");

  // Views without EXIF (re-encoded, as some tools do) name the file and the fix.
  fs::create_directories(scratch / "bare");
  for (const auto& entry : fs::directory_iterator(plant / "images")) {
    const std::string bytes = Slurp(entry.path());
    const cv::Mat image = cv::imdecode(std::vector<unsigned char>(bytes.begin(), bytes.end()), cv::IMREAD_COLOR);
    cv::imwrite((scratch / "bare" / entry.path().filename()).string(), image);
  }
  r = testing::RunCli(fmt::format("-q reconstruct --images {} --rig {} --timestamps exif --out {}",
                                  (scratch / "bare").string(), (plant / "truth" / "rig.yml").string(),
                                  (scratch / "none").string()),
                      scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("no EXIF DateTimeOriginal"), std::string::npos) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("--timestamps"), std::string::npos) << r.stderr_text;
  EXPECT_FALSE(fs::exists(scratch / "none"));
}

}  // namespace
}  // namespace panicle3d
