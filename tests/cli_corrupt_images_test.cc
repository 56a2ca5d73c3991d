// A view whose JPEG data is damaged but still decodes (as garbage): every command that
// reads views refuses it with one line naming the file, exit 1 and no output, and
// --allow-corrupt-images uses it with a warning (in report.json for reconstruct).
#include <algorithm>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "panicle3d/segmentation2d/architecture.h"
#include "panicle3d/segmentation2d/segnet_model.h"
#include "simulation_cache.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;
using testing::Slurp;

fs::path SmallPlant() { return testing::SmallCliPlant(); }

// The plant's views with view_003.jpg damaged, in scratch/images: only its last rows (the
// pot, which decodes as grey), so that the view, accepted, still shows the plant.
fs::path DamagedViews(const fs::path& plant, const testing::ScratchDir& scratch) {
  const fs::path images = scratch / "images";
  fs::create_directories(images);
  for (const auto& entry : fs::directory_iterator(plant / "images")) {
    fs::copy_file(entry.path(), images / entry.path().filename());
  }
  testing::DamageJpeg(images / "view_003.jpg", 3, 0, 0.97);
  return images;
}

void ExpectRefused(const testing::CommandResult& r, const fs::path& output) {
  EXPECT_EQ(r.exit_code, 1) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("view_003.jpg: corrupt or truncated JPEG data"), std::string::npos) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("--allow-corrupt-images"), std::string::npos) << r.stderr_text;
  EXPECT_EQ(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n'), 1) << r.stderr_text;
  EXPECT_FALSE(fs::exists(output)) << output;
}

TEST(CliCorruptImages, ReconstructRefusesADamagedViewOrRecordsIt) {
  const fs::path plant = SmallPlant();
  testing::ScratchDir scratch;
  const fs::path images = DamagedViews(plant, scratch);
  const std::string inputs =
      fmt::format("-q reconstruct --images {} --rig {} --timestamps {} --voxel-mm 4 --grid-dims 100,100,110 "
                  "--grid-origin=-200,-200,0",
                  images.string(), (plant / "truth" / "rig.yml").string(), (plant / "timestamps.txt").string());
  ExpectRefused(testing::RunCli(inputs + " --out " + (scratch / "refused").string(), scratch.path()),
                scratch / "refused");
  const auto accepted =
      testing::RunCli(inputs + " --allow-corrupt-images --out " + (scratch / "accepted").string(), scratch.path());
  ASSERT_EQ(accepted.exit_code, 0) << accepted.stderr_text;
  EXPECT_NE(accepted.stderr_text.find("view_003.jpg"), std::string::npos) << "warned on stderr too";
  const nlohmann::json report = nlohmann::json::parse(Slurp(scratch / "accepted" / "report.json"));
  std::size_t noted = 0;
  for (const auto& warning : report.at("warnings")) {
    noted += warning.get<std::string>().find("view_003.jpg: corrupt or truncated JPEG data") != std::string::npos;
  }
  EXPECT_EQ(noted, 1u) << report.at("warnings").dump();
  EXPECT_EQ(report.at("options").at("allow_corrupt_images"), true);
}

TEST(CliCorruptImages, SilhouettesAndSegmentRefuseADamagedView) {
  const fs::path plant = SmallPlant();
  testing::ScratchDir scratch;
  const fs::path images = DamagedViews(plant, scratch);
  ExpectRefused(testing::RunCli(fmt::format("-q silhouettes --images {} --out {}", images.string(),
                                            (scratch / "silhouettes").string()),
                                scratch.path()),
                scratch / "silhouettes");
  const auto accepted = testing::RunCli(fmt::format("-q silhouettes --images {} --allow-corrupt-images --out {}",
                                                    images.string(), (scratch / "accepted").string()),
                                        scratch.path());
  EXPECT_EQ(accepted.exit_code, 0) << accepted.stderr_text;
  EXPECT_TRUE(fs::exists(scratch / "accepted" / "view_003.png"));
  segmentation2d::SegNetModel model = segmentation2d::SegNetModel::Create(segmentation2d::Architecture::kSegNetLite, 1);
  model.set_training_image_size({600, 400});
  model.Save(scratch / "model.pt");
  ExpectRefused(testing::RunCli(fmt::format("-q segment --model {} --images {} --out {}",
                                            (scratch / "model.pt").string(), images.string(),
                                            (scratch / "masks").string()),
                                scratch.path()),
                scratch / "masks");
}

}  // namespace
}  // namespace panicle3d
