#include "panicle3d/report/plant_sections.h"

#include <fmt/format.h>

#include "panicle3d/report/html.h"
#include "panicle3d/report/svg_charts.h"
#include "panicle3d/report/trait_order.h"

namespace panicle3d::report {
namespace {

std::string JsonValueText(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) return fmt::format("{:.6g}", v.get<double>());
  return v.dump();
}

std::string Row(const std::vector<std::string>& cells, const std::string& attributes = {}) {
  std::string row = "<tr" + attributes + ">";
  for (const std::string& c : cells) row += "<td>" + c + "</td>";
  return row + "</tr>\n";
}

std::string Swatch(const Eigen::Vector3d& rgb) {
  if (!rgb.allFinite()) return "";
  return fmt::format(
      R"x(<span class="swatch" title="{:.0f} {:.0f} {:.0f}" style="background:rgb({:.0f},{:.0f},{:.0f})"></span>)x",
      rgb.x(), rgb.y(), rgb.z(), rgb.x(), rgb.y(), rgb.z());
}

}  // namespace

std::string WarningsSection(const std::vector<std::string>& warnings, const std::vector<std::string>& notes) {
  if (warnings.empty() && notes.empty()) {
    return "<section class=\"ok\" id=\"warnings\" data-warnings=\"0\"><h2>Warnings</h2><p>None: every stage "
           "ran without a warning.</p></section>\n";
  }
  std::string html = fmt::format("<section class=\"warnings\" id=\"warnings\" data-warnings=\"{}\"><h2>{} "
                                 "warning{}</h2><ul>",
                                 warnings.size() + notes.size(), warnings.size() + notes.size(),
                                 warnings.size() + notes.size() == 1 ? "" : "s");
  for (const std::string& w : warnings) html += "<li>" + Escape(w) + "</li>";
  for (const std::string& n : notes) html += "<li>report: " + Escape(n) + "</li>";
  return html + "</ul></section>\n";
}

std::string ViewerSection(const PackedClouds& packed) {
  std::string html = "<section><h2>Plant in 3D</h2>\n<div class=\"controls\">";
  for (const auto& spec : packed.specs) {
    const std::string name = spec.at("name");
    html += fmt::format(R"(<label><input type="checkbox" data-cloud="{}"{}> {} ({} points)</label>)", name,
                        spec.at("visible").get<bool>() ? " checked" : "", name, spec.at("total").get<std::size_t>());
  }
  html += R"(<label>point size <input type="range" id="point-size" min="1" max="8" step="1" value="2"></label>)";
  html += R"(<button type="button" id="reset-view">reset view</button></div>)";
  if (packed.shown < packed.total) {
    html += fmt::format("<p class=\"note\" id=\"decimated\">Thinned for the viewer: {} of {} points are drawn "
                        "(every cloud evenly). The PLY files hold them all.</p>",
                        packed.shown, packed.total);
  }
  html += "<div id=\"viewer\" data-points-drawn=\"0\"></div>\n";
  html += "<p>Drag to orbit, scroll to zoom, right-drag to pan. Click a panicle in the table to highlight it.</p>";
  html += "</section>\n";
  for (std::size_t i = 0; i < packed.base64.size(); ++i) {
    html += fmt::format("<script type=\"application/octet-stream\" id=\"cloud-{}\">{}</script>\n",
                        packed.specs[i].at("name").get<std::string>(), packed.base64[i]);
  }
  return html;
}

std::string TraitsSection(const nlohmann::json& traits, const std::vector<traits::PanicleTraits>& panicles) {
  std::string html = "<section><h2>Traits</h2><dl class=\"facts\" id=\"plant-traits\">";
  std::vector<std::string> keys;
  for (const auto& [key, value] : traits.items()) keys.push_back(key);
  for (const std::string& key : OrderTraits(keys)) {
    html += "<dt>" + Escape(key) + "</dt><dd>" + Escape(JsonValueText(traits.at(key))) + "</dd>";
  }
  html += "</dl>\n";
  if (panicles.empty()) return html + "<p>No panicle instance was found.</p></section>\n";
  html += "<h2>Panicles</h2><div class=\"scroll\"><table id=\"panicles\"><thead><tr>";
  for (const char* h : {"panicle", "voxels", "volume mm³", "length mm", "primary branches", "convex hull mm³",
                        "droop °", "greenness", "colour", "base z mm", "tip z mm"}) {
    html += std::string("<th>") + h + "</th>";
  }
  html += "</tr></thead><tbody>\n";
  for (const traits::PanicleTraits& p : panicles) {
    html += Row({std::to_string(p.panicle), std::to_string(p.voxels), Number(p.volume_mm3, 0), Number(p.length_mm, 1),
                 std::to_string(p.primary_branches), Number(p.convex_hull_mm3, 0), Number(p.droop_deg, 1),
                 Number(p.greenness, 3), Swatch(p.rgb), Number(p.base_mm.z(), 1), Number(p.tip_mm.z(), 1)},
                fmt::format(" data-panicle=\"{}\"", p.panicle));
  }
  return html + "</tbody></table></div></section>\n";
}

std::string StripSection(const std::vector<StripImage>& strip) {
  if (strip.empty()) return "";
  std::string html = "<section><h2>Voting views</h2><p>Silhouette outline in cyan, 2D panicle mask in "
                     "magenta.</p><div class=\"strip\" id=\"views\">";
  for (const StripImage& view : strip) {
    html += "<figure>";
    if (!view.jpeg_base64.empty()) {
      html += fmt::format(R"(<img alt="{}" width="{}" height="{}" src="data:image/jpeg;base64,{}">)", Escape(view.name),
                          view.width, view.height, view.jpeg_base64);
    }
    html += "<figcaption>" + Escape(view.name) + (view.note.empty() ? "" : ": " + Escape(view.note)) +
            "</figcaption></figure>";
  }
  return html + "</div></section>\n";
}

std::string RunSection(const nlohmann::json& report) {
  std::vector<std::pair<std::string, double>> bars;
  double total = 0;
  for (const auto& s : report.value("stages", nlohmann::json::array())) {
    bars.emplace_back(s.at("name").get<std::string>(), s.at("seconds").get<double>());
    total += bars.back().second;
  }
  std::string html = "<section><h2>Stages</h2>" + BarChartSvg(bars, "s");
  html += "<dl class=\"facts\">";
  html += fmt::format("<dt>total</dt><dd>{} s</dd>", Number(total, 2));
  if (report.contains("peak_rss_bytes")) {
    html += fmt::format("<dt>peak memory</dt><dd id=\"peak-memory\">{} MiB</dd>",
                        Number(report.at("peak_rss_bytes").get<double>() / (1 << 20), 0));
  }
  if (report.contains("decode_reduction")) {
    html += "<dt>decode reduction</dt><dd>" + JsonValueText(report.at("decode_reduction")) + "</dd>";
  }
  const nlohmann::json counts = report.value("counts", nlohmann::json::object());  // items() keeps no copy
  for (const auto& [key, value] : counts.items()) {
    html += "<dt>" + Escape(key) + "</dt><dd>" + Escape(JsonValueText(value)) + "</dd>";
  }
  return html + "</dl></section>\n";
}

std::string OptionsSection(const nlohmann::json& report) {
  std::string html = "<section><h2>Options</h2><p>As resolved for this run (defaults included); "
                     "<code>--options report.json</code> replays them.</p><div class=\"scroll\"><table "
                     "id=\"options\"><thead><tr><th>option</th><th>value</th></tr></thead><tbody>";
  const nlohmann::json options = report.value("options", nlohmann::json::object());  // items() keeps no copy
  for (const auto& [key, value] : options.items()) {
    html += Row({Escape(key), Escape(JsonValueText(value))});
  }
  html += "</tbody></table></div>";
  const nlohmann::json inputs = report.value("inputs", nlohmann::json::array());
  html += fmt::format("<p>{} input files, each with its SHA-256 in report.json.</p></section>\n", inputs.size());
  return html;
}

}  // namespace panicle3d::report
