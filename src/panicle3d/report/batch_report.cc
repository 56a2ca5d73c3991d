#include "panicle3d/report/batch_report.h"

#include <cctype>
#include <set>

#include <fmt/format.h>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/report/html.h"
#include "panicle3d/report/svg_charts.h"
#include "panicle3d/report/trait_order.h"

namespace panicle3d::report {
namespace fs = std::filesystem;
namespace {

// A numeric column of the plant table: its key in the page's data and where it comes from.
struct Column {
  std::string key, heading;
  std::string section;  // the plant's "counts" or "traits", or "" for the plant itself
  int decimals;
};

std::vector<Column> Columns(const nlohmann::json& plants) {
  std::vector<Column> columns{{"views", "views", "counts", 0}};
  std::vector<std::string> traits;
  for (const auto& p : plants) {
    const nlohmann::json plant_traits = p.value("traits", nlohmann::json::object());  // items() keeps no copy
    for (const auto& [key, value] : plant_traits.items()) {
      if (std::find(traits.begin(), traits.end(), key) == traits.end()) traits.push_back(key);
    }
  }
  for (const std::string& t : OrderTraits(traits)) {
    // Counts and volumes (mm³, in the thousands) as whole numbers.
    const bool whole = t.find("count") != std::string::npos || t.find("mm3") != std::string::npos;
    columns.push_back({t, t, "traits", whole ? 0 : 2});
  }
  columns.push_back({"total_seconds", "seconds", "", 1});
  columns.push_back({"peak_rss_mb", "peak MiB", "", 0});
  return columns;
}

double Value(const nlohmann::json& plant, const Column& c) {
  const nlohmann::json* section = &plant;
  if (!c.section.empty()) {
    const auto it = plant.find(c.section);
    if (it == plant.end() || !it->is_object()) return std::numeric_limits<double>::quiet_NaN();
    section = &*it;
  }
  const auto it = section->find(c.key);
  return it != section->end() && it->is_number() ? it->get<double>() : std::numeric_limits<double>::quiet_NaN();
}

// A relative link to <plant>/report.html: "./" first (no scheme such as javascript:) and
// the name percent-encoded, so that any folder name links to its own folder.
std::string PlantLink(const std::string& plant) {
  std::string href = "./";
  for (const unsigned char c : plant) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      href += char(c);
    } else {
      href += fmt::format("%{:02X}", c);
    }
  }
  return href + "/report.html";
}

std::string PlantTable(const nlohmann::json& plants, const std::vector<Column>& columns, const fs::path& batch_dir) {
  std::string html = R"(<div class="scroll"><table id="plants"><thead><tr><th data-type="text">plant</th>)";
  html += R"(<th data-type="text">status</th>)";
  for (const Column& c : columns) html += "<th data-type=\"number\">" + Escape(c.heading) + "</th>";
  html += "<th data-type=\"text\">reason</th></tr></thead><tbody>\n";
  for (const auto& p : plants) {
    const std::string plant = p.value("plant", std::string()), status = p.value("status", std::string());
    const bool linked = fs::exists(batch_dir / plant / "report.html");
    html += fmt::format("<tr data-status=\"{}\"><td data-value=\"{}\">", Escape(status), Escape(plant));
    html += linked ? fmt::format("<a href=\"{}\">{}</a>", PlantLink(plant), Escape(plant)) : Escape(plant);
    html += fmt::format("</td><td data-value=\"{0}\" class=\"status-{0}\">{0}</td>", Escape(status));
    for (const Column& c : columns) {
      const std::string v = Number(Value(p, c), c.decimals);
      html += fmt::format("<td data-value=\"{}\">{}</td>", v, v);
    }
    const std::string reason = p.value("reason", std::string());
    html += fmt::format("<td data-value=\"{0}\">{0}</td></tr>\n", Escape(reason));
  }
  return html + "</tbody></table></div>";
}

std::string FailedSection(const nlohmann::json& plants) {
  std::string items;
  std::size_t failed = 0;
  for (const auto& p : plants) {
    if (p.value("status", std::string()) != "failed") continue;
    ++failed;
    items += "<li><b>" + Escape(p.value("plant", std::string())) + "</b>: " + Escape(p.value("reason", std::string())) +
             "</li>";
  }
  if (failed == 0)
    return "<section class=\"ok\" id=\"failed\" data-failed=\"0\"><h2>Failed plants</h2><p>None.</p></section>\n";
  return fmt::format(
      "<section class=\"failures\" id=\"failed\" data-failed=\"{}\"><h2>{} failed plant{}</h2><ul>{}</ul></section>\n",
      failed, failed, failed == 1 ? "" : "s", items);
}

std::string ChartsSection(const nlohmann::json& plants, const std::vector<Column>& columns) {
  std::string html = "<section><h2>Across the population</h2><div class=\"charts\" id=\"histograms\">";
  for (const Column& c : columns) {
    std::vector<double> values;
    for (const auto& p : plants) values.push_back(Value(p, c));
    html += HistogramSvg(c.heading, values);
  }
  html += "</div><h2>Two traits</h2><div class=\"controls\"><label>x <select id=\"scatter-x\">";
  // x: the first trait, y: the second (columns[0] is the views).
  const auto options = [&](std::size_t selected) {
    std::string list;
    for (std::size_t i = 0; i < columns.size(); ++i) {
      list += fmt::format("<option value=\"{}\"{}>{}</option>", Escape(columns[i].key),
                          i == selected ? " selected" : "", Escape(columns[i].heading));
    }
    return list;
  };
  html += options(std::min<std::size_t>(1, columns.size() - 1)) +
          "</select></label><label>y <select id=\"scatter-y\">" +
          options(std::min<std::size_t>(2, columns.size() - 1)) + "</select></label></div>";
  return html + "<svg id=\"scatter\" width=\"560\" height=\"380\" role=\"img\"></svg></section>\n";
}

nlohmann::json PlantPoints(const nlohmann::json& plants, const std::vector<Column>& columns) {
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : plants) {
    nlohmann::json point = {{"plant", p.value("plant", std::string())}};
    for (const Column& c : columns) point[c.key] = Value(p, c);  // NaN is written null
    points.push_back(point);
  }
  return points;
}

// The shape BatchReportHtml relies on: an object with a list of plants, each an object
// whose plant, status and reason are text.
void CheckSummary(const nlohmann::json& summary, const fs::path& path) {
  if (!summary.is_object() || !summary.contains("plants") || !summary.at("plants").is_array()) {
    ThrowInputError("{}: not a batch summary (no \"plants\" list); give a folder `panicle3d batch` wrote",
                    path.string());
  }
  for (const auto& p : summary.at("plants")) {
    const bool texts = p.is_object() && p.contains("plant") && p.at("plant").is_string() &&
                       p.value("status", nlohmann::json("")).is_string() &&
                       p.value("reason", nlohmann::json("")).is_string();
    if (!texts) {
      ThrowInputError("{}: a plant entry is not {{\"plant\": text, \"status\": text, ...}}: {}; run `panicle3d batch "
                      "--collect` to rewrite it",
                      path.string(), p.dump().substr(0, 80));
    }
  }
}

}  // namespace

std::string BatchReportHtml(const nlohmann::json& summary, const fs::path& batch_dir, ReportResult* result) {
  nlohmann::json plants = summary.value("plants", nlohmann::json::array());
  for (auto& p : plants) {
    if (p.contains("peak_rss_bytes") && p.at("peak_rss_bytes").is_number()) {
      p["peak_rss_mb"] = p.at("peak_rss_bytes").get<double>() / (1 << 20);
    }
  }
  const std::vector<Column> columns = Columns(plants);
  const std::string title = fs::weakly_canonical(fs::absolute(batch_dir)).filename().string();
  Page page;
  page.title = "panicle3d batch: " + title;
  page.body = fmt::format("<header><h1>{}</h1><p>{} plants · {} done · {} failed · from {}</p></header>\n<main>\n",
                          Escape(title), plants.size(), summary.value("done", 0), summary.value("failed", 0),
                          Escape(summary.value("plants_root", std::string())));
  page.body += FailedSection(plants);
  page.body += "<section><h2>Plants</h2><div class=\"controls\"><label>filter <input type=\"search\" id=\"filter\" "
               "placeholder=\"plant, status or value\"></label><label>status <select id=\"status-filter\"><option "
               "value=\"\">all</option><option>done</option><option>failed</option><option>pending</option></select>"
               "</label><span>click a column heading to sort</span></div>";
  page.body += PlantTable(plants, columns, batch_dir) + "</section>\n";
  page.body += ChartsSection(plants, columns);
  page.body += "</main>\n<script type=\"application/json\" id=\"p3d-data\">" +
               ScriptJson({{"plants", PlantPoints(plants, columns)}}) + "</script>\n";
  page.scripts = {"batch_report.js"};
  result->batch = true;
  result->rows = plants.size();
  return PageHtml(page);
}

ReportResult WriteBatchReport(const fs::path& batch_dir) {
  const fs::path path = batch_dir / "summary.json";
  const nlohmann::json summary =
      ReadJsonFile(path, "give a folder `panicle3d batch` wrote; `panicle3d batch --collect` rewrites its summary");
  CheckSummary(summary, path);
  ReportResult result;
  std::string html;
  try {
    html = BatchReportHtml(summary, batch_dir, &result);
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: unexpected content ({}); run `panicle3d batch --collect` to rewrite it", path.string(),
                    e.what());
  }
  result.path = batch_dir / "report.html";
  WriteBytesAtomically(result.path, html);
  result.bytes = html.size();
  return result;
}

}  // namespace panicle3d::report
