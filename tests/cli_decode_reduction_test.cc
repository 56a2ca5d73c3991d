// The default decode reduction is full resolution (issue 27, item 2): where the voxel
// footprint would allow a smaller decode, `reconstruct` still carves from full-size
// views unless --decode-reduction 0 asks for the footprint rule.
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "simulation_cache.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;

// 16 mm voxels: at 600x400 a voxel spans about 3 px at the far side of the grid, so the
// footprint rule would decode at 1/2.
const std::string kCoarseGrid = " --voxel-mm 16 --grid-dims 50,50,55 --grid-origin=-400,-400,0";

testing::CommandResult Reconstruct(const fs::path& plant, const fs::path& out, const std::string& extra) {
  return testing::RunCli(fmt::format("-q reconstruct --images {} --rig {} --timestamps {}{} --out {}{}",
                                     (plant / "images").string(), (plant / "truth" / "rig.yml").string(),
                                     (plant / "timestamps.txt").string(), kCoarseGrid, out.string(), extra),
                         out.parent_path());
}

int ReductionUsed(const fs::path& out) {
  return nlohmann::json::parse(testing::Slurp(out / "report.json")).at("decode_reduction").get<int>();
}

TEST(CliDecodeReduction, TheDefaultIsFullResolutionWhereTheFootprintRuleWouldReduce) {
  const fs::path plant = testing::SmallCliPlant();
  testing::ScratchDir scratch;
  const auto by_default = Reconstruct(plant, scratch / "default", "");
  ASSERT_EQ(by_default.exit_code, 0) << by_default.stderr_text;
  EXPECT_EQ(ReductionUsed(scratch / "default"), 1);
  const auto full = Reconstruct(plant, scratch / "full", " --decode-reduction 1");
  ASSERT_EQ(full.exit_code, 0) << full.stderr_text;
  EXPECT_EQ(testing::Slurp(scratch / "default" / "SRM.ply"), testing::Slurp(scratch / "full" / "SRM.ply"));

  const auto footprint = Reconstruct(plant, scratch / "footprint", " --decode-reduction 0");
  ASSERT_EQ(footprint.exit_code, 0) << footprint.stderr_text;
  EXPECT_GE(ReductionUsed(scratch / "footprint"), 2) << "the footprint rule reduces on this grid";
  EXPECT_NE(testing::Slurp(scratch / "footprint" / "SRM.ply"), testing::Slurp(scratch / "full" / "SRM.ply"))
      << "a reduced decode carves differently";
}

}  // namespace
}  // namespace panicle3d
