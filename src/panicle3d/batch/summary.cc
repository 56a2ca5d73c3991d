// OUT/summary.csv and OUT/summary.json: one row per plant of the population.
#include <fmt/format.h>

#include "panicle3d/batch/batch.h"
#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/report/batch_report.h"
#include "panicle3d/traits/panicle_table.h"

namespace panicle3d::batch {
namespace fs = std::filesystem;
namespace {

// Stage names as `run` reports them, in pipeline order.
const char* const kStages[] = {"silhouettes", "segment2d", "voting_masks", "decode", "sfs",   "view_check",
                               "ssrm",        "recarve",   "segment3d",    "traits", "write", "report"};

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"') quoted += '"';
    quoted += c == '\n' ? ' ' : c;
  }
  return quoted + "\"";
}

template <typename T>
std::string Field(const nlohmann::json& j, const nlohmann::json::json_pointer& at, const char* format) {
  if (!j.contains(at) || j.at(at).is_null()) return "";
  return fmt::format(fmt::runtime(format), j.at(at).get<T>());
}

// The text of OUT/panicles.csv: every panicle of every plant done, with its plant. A
// plant done by a panicle3d without panicle instances has no table and no rows here
// (its summary row has no panicle count either).
std::string PopulationPanicles(const BatchOptions& options, const BatchResult& result) {
  std::string csv = traits::PanicleHeader(true);
  for (const PlantRow& row : result.rows) {
    const fs::path table = options.out_dir / row.plant / "panicles.csv";
    if (row.status != PlantStatus::kDone || !fs::exists(table)) continue;
    csv += traits::PanicleRows(traits::ReadPanicleTable(table), CsvField(row.plant));
  }
  return csv;
}

// The views the plant's view check found inconsistent, separated by semicolons (file
// names may hold spaces); empty where the report has no check.
std::string InconsistentViews(const nlohmann::json& report) {
  const nlohmann::json::json_pointer at("/view_consistency/inconsistent");
  if (!report.is_object() || !report.contains(at) || !report.at(at).is_array()) return "";
  std::string names;
  for (const auto& name : report.at(at)) {
    if (!name.is_string()) continue;
    names += (names.empty() ? "" : ";") + name.get<std::string>();
  }
  return CsvField(names);
}

}  // namespace

void WriteSummary(const BatchOptions& options, const BatchResult& result) {
  // Read before anything is written, so a malformed plant table leaves the summary as it was.
  const std::string panicles = PopulationPanicles(options, result);
  std::string csv =
      "plant,status,reason,views,voting_views,inconsistent_views,srm,ssrm,pm,spm,height_mm,panicle_volume_mm3";
  csv += ",panicle_count,mean_panicle_length_mm,sd_panicle_length_mm,total_panicle_volume_mm3,mean_greenness";
  for (const char* s : kStages) csv += fmt::format(",{}_s", s);
  csv += ",total_s,peak_rss_mb,version,parameters_hash\n";
  nlohmann::json plants = nlohmann::json::array();
  using P = nlohmann::json::json_pointer;
  for (const PlantRow& row : result.rows) {
    const nlohmann::json& r = row.report;
    double total = 0;
    std::map<std::string, double> stage_seconds;
    if (r.is_object() && r.contains("stages")) {
      for (const auto& s : r.at("stages")) {
        stage_seconds[s.at("name").get<std::string>()] += s.at("seconds").get<double>();
        total += s.at("seconds").get<double>();
      }
    }
    csv += fmt::format("{},{},{}", CsvField(row.plant), ToString(row.status), CsvField(row.reason));
    for (const char* key : {"views", "voting_views"})
      csv += "," + Field<std::uint64_t>(r, P("/counts/" + std::string(key)), "{}");
    csv += "," + InconsistentViews(r);
    for (const char* key : {"SRM", "SSRM", "PM", "SPM"}) {
      csv += "," + Field<std::uint64_t>(r, P("/counts/" + std::string(key)), "{}");
    }
    csv += "," + Field<double>(r, P("/traits/height_mm"), "{:.1f}");
    csv += "," + Field<double>(r, P("/traits/panicle_volume_mm3"), "{:.0f}");
    csv += "," + Field<std::uint64_t>(r, P("/traits/panicle_count"), "{}");
    csv += "," + Field<double>(r, P("/traits/mean_panicle_length_mm"), "{:.2f}");
    csv += "," + Field<double>(r, P("/traits/sd_panicle_length_mm"), "{:.2f}");
    csv += "," + Field<double>(r, P("/traits/total_panicle_volume_mm3"), "{:.0f}");
    csv += "," + Field<double>(r, P("/traits/mean_greenness"), "{:.4f}");
    for (const char* s : kStages) csv += stage_seconds.count(s) ? fmt::format(",{:.2f}", stage_seconds[s]) : ",";
    csv += r.is_object() ? fmt::format(",{:.2f}", total) : ",";
    csv +=
        r.contains("peak_rss_bytes") ? fmt::format(",{:.0f}", r.at("peak_rss_bytes").get<double>() / (1 << 20)) : ",";
    csv += "," + (r.contains("version") ? r.at("version").get<std::string>() : std::string());
    csv += "," + row.parameters_hash + "\n";
    nlohmann::json entry = {{"plant", row.plant},
                            {"status", ToString(row.status)},
                            {"reason", row.reason},
                            {"parameters_hash", row.parameters_hash}};
    if (r.is_object()) {
      entry["counts"] = r.value("counts", nlohmann::json::object());
      entry["traits"] = r.value("traits", nlohmann::json::object());
      entry["stages"] = r.value("stages", nlohmann::json::array());
      entry["total_seconds"] = total;
      entry["peak_rss_bytes"] = r.value("peak_rss_bytes", nlohmann::json());
      entry["version"] = r.value("version", std::string());
    }
    plants.push_back(entry);
  }
  const nlohmann::json summary = {{"plants_root", options.plants_root.string()},
                                  {"done", result.computed + result.skipped_complete},
                                  {"failed", result.failed},
                                  {"ignored_folders", result.ignored},
                                  {"plants", plants}};
  report::ReportResult page;
  const std::string html = report::BatchReportHtml(summary, options.out_dir, &page);
  WriteBytesAtomically(options.out_dir / "summary.csv", csv);
  WriteBytesAtomically(options.out_dir / "panicles.csv", panicles);
  WriteBytesAtomically(options.out_dir / "summary.json", JsonText(summary));
  WriteBytesAtomically(options.out_dir / "report.html", html);
}

}  // namespace panicle3d::batch
