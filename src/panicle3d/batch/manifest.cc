#include "panicle3d/batch/manifest.h"

#include "panicle3d/core/checksum.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/core/options.h"
#include "panicle3d/core/provenance.h"

namespace panicle3d::batch {
namespace fs = std::filesystem;

pipeline::RunOptions PlantRunOptions(const BatchOptions& options, const PlantInput& plant, const fs::path& out) {
  pipeline::RunOptions run = options.run;
  run.reconstruct.images_dir = fs::absolute(plant.images_dir);
  run.reconstruct.rig_path = fs::absolute(options.rig_path);
  const ViewSourceOptions& views = run.reconstruct.views;
  if (views.timestamps.empty() && views.angles_file.empty() && views.views_evenly == 0) {
    if (!plant.timestamps) {
      ThrowInputError("{}: no timestamps.txt; add one, read the capture times from the photos with `timestamps` exif, "
                      "or give the views with `views_evenly` N or `angles_file` FILE",
                      plant.dir.string());
    }
    run.reconstruct.views.timestamps = fs::absolute(*plant.timestamps);
  }
  if (!options.panicle_masks_subdir.empty()) {
    run.panicle_masks_dir = fs::absolute(plant.panicle_masks_dir);
  } else {
    run.model_path = fs::absolute(options.model_path);
  }
  run.out_dir = fs::absolute(out);
  return run;
}

nlohmann::json BuildManifest(const BatchOptions& options, const PlantInput& plant) {
  pipeline::RunOptions run = PlantRunOptions(options, plant, options.out_dir / plant.name);
  const OptionSet set = OptionSet::Declared(&run);
  nlohmann::json resolved = nlohmann::json::object();
  for (const Option& o : set.options()) {
    if (o.affects_output && o.kind != OptionKind::kPath) resolved[o.name] = o.get();
  }
  // Files outside the plant folder (rig, model, background) are named by file name, so
  // that moving the shared files elsewhere recomputes nothing.
  nlohmann::json inputs = ChecksumInputs(set, fs::absolute(plant.dir));
  for (nlohmann::json& entry : inputs) {
    const fs::path file = entry["file"].get<std::string>();
    if (file.is_absolute()) entry["file"] = file.filename().string();
  }
  nlohmann::json manifest = {
      {"plant", plant.name}, {"options", resolved}, {"inputs", inputs}, {"panicle3d_version", PANICLE3D_VERSION}};
  manifest["parameters_hash"] = ParametersHash(manifest);
  return manifest;
}

std::string ParametersHash(const nlohmann::json& manifest) {
  // nlohmann::json keeps object keys sorted, so dump() is canonical.
  const nlohmann::json hashed = {{"options", manifest.at("options")}, {"inputs", manifest.at("inputs")}};
  return Sha256OfBytes(JsonText(hashed, -1));
}

}  // namespace panicle3d::batch
