#pragma once
// JSON documents panicle3d writes (report.json, summaries) carry file names, which on
// Linux are bytes, not necessarily UTF-8: nlohmann::json::dump throws on invalid UTF-8,
// so every writer goes through here and such bytes become U+FFFD instead.
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace panicle3d {

// `value` as text (indented by `indent` spaces, -1 = compact), followed by a newline when
// indented.
inline std::string JsonText(const nlohmann::json& value, int indent = 2) {
  std::string text = value.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
  if (indent >= 0) text += '\n';
  return text;
}

// The JSON document in `path`; InputError "<path>: cannot be read; <fix>" or "<path>: not
// JSON (<parser's message>); <fix>" otherwise.
nlohmann::json ReadJsonFile(const std::filesystem::path& path, const std::string& fix);

}  // namespace panicle3d
