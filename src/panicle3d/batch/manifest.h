#pragma once
// A plant's manifest.json: what its outputs were computed from. `options` holds every
// resolved `run` option that can change the outputs (defaults included; paths are left
// out, the files they name are in `inputs`), `inputs` the name, size and SHA-256 of every
// file the plant's run reads (images, timestamps, rig, model or masks, silhouettes,
// background photo). A plant is up to date iff its manifest's parameters_hash, the
// SHA-256 of those two, equals the current one: a changed default, file or option
// recomputes it, a default spelled out does not.
#include <string>

#include <nlohmann/json.hpp>

#include "panicle3d/batch/batch.h"

namespace panicle3d::batch {

// The run options of one plant: the shared ones plus its images, rig, model or masks,
// timestamps (unless the shared options give the views) and out folder.
pipeline::RunOptions PlantRunOptions(const BatchOptions& options, const PlantInput& plant,
                                     const std::filesystem::path& out);

// Checksums every input of `plant`.
nlohmann::json BuildManifest(const BatchOptions& options, const PlantInput& plant);

// SHA-256 of the manifest's "options" and "inputs".
std::string ParametersHash(const nlohmann::json& manifest);

}  // namespace panicle3d::batch
