// report.json records every resolved option and a checksum of every input, and
// `--options report.json` replays a run to byte-identical clouds.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "panicle3d/core/checksum.h"
#include "simulation_cache.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;
using testing::Slurp;

fs::path SmallPlant() { return testing::SmallCliPlant(); }

std::string Inputs(const fs::path& plant) {
  return fmt::format("--images {} --rig {} --timestamps {}", (plant / "images").string(),
                     (plant / "truth" / "rig.yml").string(), (plant / "timestamps.txt").string());
}

const std::string kGrid = "--voxel-mm 4 --grid-dims 100,100,110 --grid-origin=-200,-200,0";

TEST(Provenance, RunReportRecordsResolvedOptionsAndInputChecksums) {
  const fs::path plant = SmallPlant();
  testing::ScratchDir scratch;
  const auto r = testing::RunCli(fmt::format("-q run {} --panicle-masks {} {} --seed-mm 12 --min-directions 4 --out {}",
                                             Inputs(plant), (plant / "masks" / "panicle").string(), kGrid,
                                             (scratch / "a").string()),
                                 scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const nlohmann::json report = nlohmann::json::parse(Slurp(scratch / "a" / "report.json"));
  const nlohmann::json& options = report.at("options");
  EXPECT_EQ(options.at("seed_mm"), 12.0);
  EXPECT_EQ(options.at("min_directions"), 4);
  EXPECT_EQ(options.at("min_sum"), 80) << "defaults are recorded too";
  EXPECT_EQ(options.at("coarse_rule"), "majority");
  EXPECT_EQ(options.at("grid_origin"), nlohmann::json({-200.0, -200.0, 0.0}));
  EXPECT_TRUE(fs::path(options.at("images").get<std::string>()).is_absolute());
  for (const char* name : {"timestamps", "background", "sfs_top_cell", "voxel_test", "memory_gb"}) {
    EXPECT_TRUE(options.contains(name)) << name;
  }
  // 8 images, the rig, the timestamps and 8 masks, each with its SHA-256.
  ASSERT_EQ(report.at("inputs").size(), 18u);
  std::size_t masks = 0;
  for (const auto& entry : report.at("inputs")) {
    const fs::path file = entry.at("file").get<std::string>();
    EXPECT_EQ(entry.at("sha256"), Sha256OfFile(file)) << file;
    EXPECT_EQ(entry.at("bytes"), fs::file_size(file)) << file;
    masks += entry.at("option") == "panicle_masks";
  }
  EXPECT_EQ(masks, 8u);
}

TEST(Provenance, RunReplaysToByteIdenticalClouds) {
  const fs::path plant = SmallPlant();
  testing::ScratchDir scratch;
  auto r = testing::RunCli(fmt::format("-q run {} --panicle-masks {} {} --seed-mm 10 --coarse-rule mask-point --out {}",
                                       Inputs(plant), (plant / "masks" / "panicle").string(), kGrid,
                                       (scratch / "a").string()),
                           scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  // From another working folder, with nothing but the report and a new output folder.
  fs::create_directories(scratch / "elsewhere");
  r = testing::RunCli(fmt::format("-q run --options {} --out {}", (scratch / "a" / "report.json").string(),
                                  (scratch / "b").string()),
                      scratch / "elsewhere");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  for (const char* cloud : {"SRM.ply", "SSRM.ply", "PM.ply", "SPM.ply"}) {
    EXPECT_EQ(Slurp(scratch / "a" / cloud), Slurp(scratch / "b" / cloud)) << cloud;
  }
  const nlohmann::json a = nlohmann::json::parse(Slurp(scratch / "a" / "report.json"));
  nlohmann::json b = nlohmann::json::parse(Slurp(scratch / "b" / "report.json"));
  EXPECT_EQ(b.at("inputs"), a.at("inputs"));
  b["options"]["out"] = a["options"]["out"];
  EXPECT_EQ(b.at("options"), a.at("options"));

  // A flag given with --options overrides the recorded value.
  r = testing::RunCli(fmt::format("-q run --options {} --coarse-rule majority --out {}",
                                  (scratch / "a" / "report.json").string(), (scratch / "c").string()),
                      scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_EQ(nlohmann::json::parse(Slurp(scratch / "c" / "report.json"))["options"]["coarse_rule"], "majority");
  EXPECT_EQ(Slurp(scratch / "a" / "SRM.ply"), Slurp(scratch / "c" / "SRM.ply"));
}

TEST(Provenance, ReconstructReplaysAndRefusesAnotherCommandsReport) {
  const fs::path plant = SmallPlant();
  testing::ScratchDir scratch;
  auto r = testing::RunCli(fmt::format("-q reconstruct {} {} --min-sum 90 --out {}", Inputs(plant), kGrid,
                                       (scratch / "a").string()),
                           scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  r = testing::RunCli(fmt::format("-q reconstruct --options {} --out {}", (scratch / "a" / "report.json").string(),
                                  (scratch / "b").string()),
                      scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_EQ(Slurp(scratch / "a" / "SRM.ply"), Slurp(scratch / "b" / "SRM.ply"));
  EXPECT_EQ(Slurp(scratch / "a" / "SSRM.ply"), Slurp(scratch / "b" / "SSRM.ply"));

  r = testing::RunCli(fmt::format("-q run --options {} --out {}", (scratch / "a" / "report.json").string(),
                                  (scratch / "c").string()),
                      scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("panicle3d reconstruct --options"), std::string::npos) << r.stderr_text;
  EXPECT_FALSE(fs::exists(scratch / "c"));
  // Without --out the replay would not know where to write: it never reuses the old folder.
  r = testing::RunCli(fmt::format("-q reconstruct --options {}", (scratch / "a" / "report.json").string()),
                      scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("--out"), std::string::npos) << r.stderr_text;
}

}  // namespace
}  // namespace panicle3d
