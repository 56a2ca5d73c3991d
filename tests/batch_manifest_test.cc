// Batch manifests: a plant is recomputed exactly when an option it resolves to, or a file
// it reads, changed.
#include <gtest/gtest.h>

#include "panicle3d/batch/manifest.h"
#include "panicle3d/batch/plants.h"
#include "test_support.h"

namespace panicle3d::batch {
namespace {
namespace fs = std::filesystem;

class ManifestTest : public testing::ScratchTest {
 protected:
  void SetUp() override {
    fs::create_directories(dir_ / "plants" / "p1" / "images");
    WriteText("plants/p1/images/view_000.jpg", "image zero");
    WriteText("plants/p1/images/view_001.jpg", "image one");
    WriteText("plants/p1/timestamps.txt", "view_000.jpg 0\nview_001.jpg 1000\n");
    options_.plants_root = dir_ / "plants";
    options_.out_dir = dir_ / "out";
    options_.rig_path = WriteText("rig.yml", "rig");
    options_.model_path = WriteText("model.pt", "weights");
  }
  std::string Hash() const {
    const Population population = DiscoverPlants(options_.plants_root);
    return BuildManifest(options_, population.plants.at(0)).at("parameters_hash");
  }
  BatchOptions options_;
};

TEST_F(ManifestTest, ListsEveryFileTheRunReads) {
  const Population population = DiscoverPlants(options_.plants_root);
  const nlohmann::json manifest = BuildManifest(options_, population.plants.at(0));
  std::vector<std::string> files;
  for (const auto& entry : manifest.at("inputs")) files.push_back(entry.at("file"));
  EXPECT_EQ(files, (std::vector<std::string>{"images/view_000.jpg", "images/view_001.jpg", "rig.yml", "timestamps.txt",
                                             "model.pt"}));
  EXPECT_FALSE(manifest.at("options").contains("images")) << "paths are hashed as the files they name";
  EXPECT_FALSE(manifest.at("options").contains("memory_gb")) << "cannot change the output";
  EXPECT_EQ(manifest.at("options").at("seed_mm"), 6.0);
}

TEST_F(ManifestTest, AChangedDefaultOrOptionChangesTheHash) {
  const std::string reference = Hash();
  EXPECT_EQ(Hash(), reference) << "deterministic";
  // A binary whose default differs resolves to another value: the same as an option given.
  options_.run.segmentation.supervoxels.seed_resolution_mm = 7;
  EXPECT_NE(Hash(), reference);
  options_.run.segmentation.supervoxels.seed_resolution_mm = 6;
  EXPECT_EQ(Hash(), reference);
  options_.run.reconstruct.memory_gb = 3;
  options_.run.reconstruct.sfs.top_cell_voxels = 32;
  EXPECT_EQ(Hash(), reference) << "memory and cell sizes change no voxel";
}

TEST_F(ManifestTest, AChangedFileChangesTheHash) {
  const std::string reference = Hash();
  WriteText("model.pt", "other weights");
  const std::string model_changed = Hash();
  EXPECT_NE(model_changed, reference);
  WriteText("plants/p1/images/view_001.jpg", "image one, retaken");
  EXPECT_NE(Hash(), model_changed);
}

TEST_F(ManifestTest, MovingTheSharedFilesChangesNothing) {
  const std::string reference = Hash();
  fs::create_directories(dir_ / "elsewhere");
  fs::rename(options_.model_path, dir_ / "elsewhere" / "model.pt");
  options_.model_path = dir_ / "elsewhere" / "model.pt";
  EXPECT_EQ(Hash(), reference);
}

}  // namespace
}  // namespace panicle3d::batch
