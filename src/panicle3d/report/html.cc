#include "panicle3d/report/html.h"

#include <cmath>

#include <fmt/format.h>
#include <openssl/evp.h>

#include "panicle3d/report/assets.h"

namespace panicle3d::report {

std::string Escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Base64(const void* bytes, std::size_t size) {
  std::string out(4 * ((size + 2) / 3), '\0');
  // EVP_EncodeBlock takes an int length: encode in chunks a multiple of 3 bytes long.
  constexpr std::size_t kChunk = 3 << 20;
  const auto* in = static_cast<const unsigned char*>(bytes);
  std::size_t written = 0;
  for (std::size_t offset = 0; offset < size; offset += kChunk) {
    const std::size_t n = std::min(kChunk, size - offset);
    written +=
        std::size_t(EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()) + written, in + offset, int(n)));
  }
  out.resize(written);
  return out;
}

std::string ScriptJson(const nlohmann::json& value) {
  // nlohmann writes NaN and infinities as null. Outside strings JSON has no <, > or &, so
  // writing them as \u escapes everywhere keeps the text's meaning, and then neither
  // "</script" nor "<!--" can change how the HTML parser ends the element.
  const std::string text = value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '<': out += "\\u003c"; break;
      case '>': out += "\\u003e"; break;
      case '&': out += "\\u0026"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Number(double value, int decimals) {
  if (!std::isfinite(value)) return "";
  return fmt::format("{:.{}f}", value, decimals);
}

std::string PageHtml(const Page& page) {
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  html += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  html += "<title>" + Escape(page.title) + "</title>\n<style>\n";
  html += ReportAsset("report.css");
  html += "</style>\n</head>\n<body>\n";
  html += page.body;
  for (const std::string& script : page.scripts) {
    html += "<script>\n";
    html += ReportAsset(script);
    html += "\n</script>\n";
  }
  html += "</body>\n</html>\n";
  return html;
}

}  // namespace panicle3d::report
