#pragma once
// A plant's manifest.json: what its outputs were computed from. Two manifests are equal
// iff the same input files (name, size, SHA-256), the same rig / model / masks and the
// same run parameters produced them, so "manifest on disk == manifest of the current
// inputs" is the test for "this plant is complete and up to date".
#include <string>

#include <nlohmann/json.hpp>

#include "panicle3d/batch/batch.h"

namespace panicle3d::batch {

// Checksums every input of `plant` (images, timestamps, rig, model or masks).
nlohmann::json BuildManifest(const BatchOptions& options, const PlantInput& plant);

// SHA-256 of the manifest's "parameters" object (rig, model, run options, version).
std::string ParametersHash(const nlohmann::json& manifest);

}  // namespace panicle3d::batch
