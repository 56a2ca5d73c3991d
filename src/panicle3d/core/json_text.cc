#include "panicle3d/core/json_text.h"

#include <fstream>

#include "panicle3d/core/error.h"

namespace panicle3d {

nlohmann::json ReadJsonFile(const std::filesystem::path& path, const std::string& fix) {
  std::ifstream in(path);
  if (!in) ThrowInputError("{}: cannot be read; {}", path.string(), fix);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: not JSON ({}); {}", path.string(), e.what(), fix);
  }
}

}  // namespace panicle3d
