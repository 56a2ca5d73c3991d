#pragma once
// The pieces of a self-contained HTML page: escaping, base64 payloads, JSON that is safe
// inside <script>, and the page around a body with the stylesheet and scripts inlined.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace panicle3d::report {

// Text safe as HTML content or a quoted attribute value.
std::string Escape(std::string_view text);

// RFC 4648 base64 (OpenSSL's encoder), for binary payloads and images.
std::string Base64(const void* bytes, std::size_t size);
inline std::string Base64(const std::vector<std::uint8_t>& bytes) { return Base64(bytes.data(), bytes.size()); }

// JSON text for a <script type="application/json"> element: <, > and & are written as
// \u escapes, so no string in it can end the element or put the parser in a comment
// state. Non-finite numbers are null.
std::string ScriptJson(const nlohmann::json& value);

// A number as a report shows it: `decimals` places, "" for NaN (a missing value).
std::string Number(double value, int decimals);

struct Page {
  std::string title;
  std::string body;                  // HTML inside <body>
  std::vector<std::string> scripts;  // asset names (assets.h), inlined in order after the body
};

// The whole document: UTF-8, report.css inlined, no external resource.
std::string PageHtml(const Page& page);

}  // namespace panicle3d::report
