#pragma once
// What a command's report.json records so that its outputs can be traced and reproduced:
// every resolved option (defaults included) and a checksum of every file the options name
// as an input. `--options report.json` replays the former; batch manifests compare both.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "panicle3d/core/options.h"

namespace panicle3d {

struct InputFile {
  std::string option;          // the option naming it (for a folder: the folder's option)
  std::filesystem::path path;  // as the option gives it
};

// The files the options' inputs are: a file option its file, a folder option the images in
// it (ListImages), in declaration order; empty options name nothing.
std::vector<InputFile> InputFiles(const OptionSet& set);

// The input paths themselves (files and folders), which no output may be or hold.
std::vector<std::filesystem::path> InputPaths(const OptionSet& set);

// [{option, file, bytes, sha256}] of InputFiles, checksummed in parallel; `file` is the
// path as given, or `name_relative_to`-relative when that is set and holds it.
nlohmann::json ChecksumInputs(const OptionSet& set, const std::filesystem::path& name_relative_to = {});

// set.ToJson() with every non-empty path made absolute, so that a replay with `--options`
// reads the same files from any working folder.
nlohmann::json ResolvedOptions(const OptionSet& set);

// The options object of a JSON file: report.json's "options" (checked to come from
// `command`), or a bare {name: value} object.
nlohmann::json ReadOptionsFile(const std::filesystem::path& path, const std::string& command);

}  // namespace panicle3d
