#include "panicle3d/batch/plants.h"

#include <algorithm>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/options.h"

namespace panicle3d::batch {
namespace fs = std::filesystem;
namespace {

bool HasImages(const fs::path& dir) {
  try {
    return !ListImages(dir).empty();
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace

Population DiscoverPlants(const fs::path& root, const std::string& panicle_masks_subdir) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) {
    ThrowOptionError("plants", "{}: not a folder; give the folder whose sub-folders are the plants", root.string());
  }
  std::vector<fs::path> folders;
  for (fs::directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    std::error_code type_error;
    if (it->is_directory(type_error)) folders.push_back(it->path());
  }
  if (ec) ThrowOptionError("plants", "{}: cannot list it ({})", root.string(), ec.message());
  std::sort(folders.begin(), folders.end());

  Population population;
  for (const fs::path& dir : folders) {
    PlantInput plant;
    plant.name = dir.filename().string();
    plant.dir = dir;
    plant.images_dir = fs::is_directory(dir / "images") ? dir / "images" : dir;
    if (!HasImages(plant.images_dir)) {
      population.ignored.push_back(plant.name);
      continue;
    }
    plant.images = ListImages(plant.images_dir);
    for (const fs::path& candidate : {dir / "timestamps.txt", plant.images_dir / "timestamps.txt"}) {
      if (!plant.timestamps && fs::is_regular_file(candidate)) plant.timestamps = candidate;
    }
    if (!panicle_masks_subdir.empty()) plant.panicle_masks_dir = dir / panicle_masks_subdir;
    population.plants.push_back(std::move(plant));
  }
  if (population.plants.empty()) {
    ThrowOptionError("plants",
                     "{}: no sub-folder holds images (each plant is ROOT/<plant>/images/*.jpg or "
                     "ROOT/<plant>/*.jpg)",
                     root.string());
  }
  return population;
}

}  // namespace panicle3d::batch
