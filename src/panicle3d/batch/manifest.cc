#include "panicle3d/batch/manifest.h"

#include "panicle3d/batch/checksum.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/json_text.h"

namespace panicle3d::batch {
namespace fs = std::filesystem;
namespace {

nlohmann::json FileEntry(const fs::path& path, const std::string& name) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) ThrowInputError("{}: cannot be read ({})", path.string(), ec.message());
  return {{"file", name}, {"bytes", std::uint64_t(size)}, {"sha256", Sha256OfFile(path)}};
}

}  // namespace

nlohmann::json BuildManifest(const BatchOptions& options, const PlantInput& plant) {
  nlohmann::json inputs = nlohmann::json::array();
  for (const fs::path& image : plant.images) inputs.push_back(FileEntry(image, "images/" + image.filename().string()));
  if (plant.timestamps) inputs.push_back(FileEntry(*plant.timestamps, "timestamps.txt"));
  if (!plant.panicle_masks_dir.empty()) {
    for (const fs::path& mask : ListImages(plant.panicle_masks_dir)) {
      inputs.push_back(FileEntry(mask, options.panicle_masks_subdir + "/" + mask.filename().string()));
    }
  }
  nlohmann::json parameters = {{"version", PANICLE3D_VERSION},
                               {"rig_sha256", Sha256OfFile(options.rig_path)},
                               {"run_arguments", options.run_arguments},
                               {"panicle_masks_subdir", options.panicle_masks_subdir}};
  parameters["model_sha256"] = options.model_path.empty() ? "" : Sha256OfFile(options.model_path);
  nlohmann::json manifest = {{"plant", plant.name}, {"parameters", parameters}, {"inputs", inputs}};
  manifest["parameters_hash"] = ParametersHash(manifest);
  return manifest;
}

std::string ParametersHash(const nlohmann::json& manifest) {
  // nlohmann::json keeps object keys sorted, so dump() is canonical.
  return Sha256OfBytes(JsonText(manifest.at("parameters"), -1));
}

}  // namespace panicle3d::batch
