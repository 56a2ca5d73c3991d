#pragma once
// A population on disk: every sub-folder of the plants root that holds images is one
// plant. A plant folder is laid out like the simulator's output (images/ and
// timestamps.txt), or holds its images directly.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace panicle3d::batch {

struct PlantInput {
  std::string name;                                 // the sub-folder's name: OUT/<name>/
  std::filesystem::path dir;                        // ROOT/<name>
  std::filesystem::path images_dir;                 // <dir>/images if present, else <dir>
  std::vector<std::filesystem::path> images;        // sorted by file name
  std::optional<std::filesystem::path> timestamps;  // <dir>/timestamps.txt (or in images_dir) when present
  std::filesystem::path panicle_masks_dir;          // <dir>/<masks subdir> when one is asked for
};

// Plants in file-name order. Sub-folders without images (and dot-folders) are not plants
// and are returned in `ignored`. Throws InputError if root is missing or holds no plant.
struct Population {
  std::vector<PlantInput> plants;
  std::vector<std::string> ignored;
};
Population DiscoverPlants(const std::filesystem::path& root, const std::string& panicle_masks_subdir = "");

}  // namespace panicle3d::batch
