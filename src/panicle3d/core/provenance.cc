#include "panicle3d/core/provenance.h"

#include <tbb/parallel_for.h>

#include "panicle3d/core/checksum.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/json_text.h"

namespace panicle3d {
namespace fs = std::filesystem;

std::vector<InputFile> InputFiles(const OptionSet& set) {
  std::vector<InputFile> files;
  for (const Option& o : set.options()) {
    if (o.kind != OptionKind::kPath || o.path_role == PathRole::kOutput) continue;
    const fs::path path = o.get().get<std::string>();
    if (path.empty() || o.IsKeyword(path.string())) continue;
    if (o.path_role == PathRole::kInputFile) {
      files.push_back({o.name, path});
      continue;
    }
    for (const fs::path& file : ListImages(path)) files.push_back({o.name, file});
  }
  return files;
}

std::vector<fs::path> InputPaths(const OptionSet& set) {
  std::vector<fs::path> paths;
  for (const Option& o : set.options()) {
    if (o.kind != OptionKind::kPath || o.path_role == PathRole::kOutput) continue;
    const std::string value = o.get().get<std::string>();
    if (!o.IsKeyword(value)) paths.emplace_back(value);
  }
  return paths;
}

nlohmann::json ChecksumInputs(const OptionSet& set, const fs::path& name_relative_to) {
  const std::vector<InputFile> files = InputFiles(set);
  std::vector<nlohmann::json> entries(files.size());
  tbb::parallel_for(std::size_t(0), files.size(), [&](std::size_t i) {
    const fs::path& path = files[i].path;
    std::error_code ec;
    const std::uintmax_t bytes = fs::file_size(path, ec);
    if (ec) ThrowInputError("{}: cannot be read ({}); check `{}`", path.string(), ec.message(), files[i].option);
    std::string name = path.string();
    if (!name_relative_to.empty()) {
      const fs::path relative = path.lexically_relative(name_relative_to);
      if (!relative.empty() && *relative.begin() != "..") name = relative.string();
    }
    entries[i] = {
        {"option", files[i].option}, {"file", name}, {"bytes", std::uint64_t(bytes)}, {"sha256", Sha256OfFile(path)}};
  });
  return entries;
}

nlohmann::json ResolvedOptions(const OptionSet& set) {
  nlohmann::json resolved = set.ToJson();
  for (const Option& o : set.options()) {
    const std::string value = resolved[o.name].is_string() ? resolved[o.name].get<std::string>() : "";
    if (o.kind == OptionKind::kPath && !value.empty() && !o.IsKeyword(value)) {
      resolved[o.name] = fs::absolute(value).lexically_normal().string();
    }
  }
  return resolved;
}

nlohmann::json ReadOptionsFile(const fs::path& path, const std::string& command) {
  const nlohmann::json j = ReadJsonFile(path, "give a report.json or a JSON object of options");
  if (!j.is_object()) ThrowInputError("{}: not a JSON object of options (docs/formats.md#options)", path.string());
  if (!j.contains("options")) return j;
  const std::string written_by = j.value("command", command);
  if (written_by != command) {
    ThrowInputError("{}: written by `panicle3d {}`; replay it with `panicle3d {} --options`", path.string(), written_by,
                    written_by);
  }
  return j.at("options");
}

}  // namespace panicle3d
