#include "panicle3d/report/plant_report.h"

#include <algorithm>

#include <fmt/format.h>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/core/options.h"
#include "panicle3d/report/cloud_payload.h"
#include "panicle3d/report/html.h"
#include "panicle3d/report/plant_sections.h"
#include "panicle3d/traits/panicle_table.h"

namespace panicle3d::report {
namespace fs = std::filesystem;
namespace {

std::string OptionPath(const nlohmann::json& report, const char* name) {
  const nlohmann::json options = report.value("options", nlohmann::json::object());
  const auto it = options.find(name);
  return it != options.end() && it->is_string() ? it->get<std::string>() : std::string();
}

// The strip's views, evenly spaced over the voting views.
std::vector<StripView> StripChoice(const std::vector<StripView>& views, int count) {
  std::vector<StripView> chosen;
  for (const std::size_t i : EvenSample(views.size(), std::size_t(std::max(count, 0)))) chosen.push_back(views[i]);
  return chosen;
}

std::vector<std::string> Warnings(const nlohmann::json& report) {
  const nlohmann::json options = report.value("options", nlohmann::json::object());
  std::vector<std::string> warnings;
  for (const auto& w : report.value("warnings", nlohmann::json::array())) {
    if (w.is_string()) {
      // The flags a user types, for each option report.json names.
      warnings.push_back(
          WithFlagNames(w.get<std::string>(), [&](const std::string& name) { return options.contains(name); }));
    }
  }
  return warnings;
}

}  // namespace

std::string PlantTitle(const nlohmann::json& report) {
  fs::path images = fs::path(OptionPath(report, "images")).lexically_normal();
  if (images.filename().empty()) images = images.parent_path();  // a trailing slash
  if (images.filename() == "images" && images.has_parent_path()) images = images.parent_path();
  const std::string name = images.filename().string();
  return name.empty() ? "plant" : name;
}

std::vector<StripView> RunStripViews(const nlohmann::json& report, const fs::path& run_dir) {
  const fs::path images = OptionPath(report, "images");
  const std::string silhouettes = OptionPath(report, "silhouettes");
  const std::string masks = OptionPath(report, "panicle_masks");
  const fs::path silhouette_dir = silhouettes.empty() ? run_dir / "masks" / "silhouette" : fs::path(silhouettes);
  const fs::path mask_dir = masks.empty() ? run_dir / "masks" / "panicle" : fs::path(masks);
  std::vector<StripView> views;
  for (const auto& name : report.value("voting_view_names", nlohmann::json::array())) {
    StripView v;
    v.name = name.get<std::string>();
    const std::string stem = fs::path(v.name).stem().string();
    v.image = images / v.name;
    if (fs::exists(silhouette_dir / (stem + ".png"))) v.silhouette = silhouette_dir / (stem + ".png");
    if (fs::exists(mask_dir / (stem + ".png"))) v.panicle_mask = mask_dir / (stem + ".png");
    views.push_back(v);
  }
  return views;
}

RunFolder ReadRunFolder(const fs::path& run_dir) {
  RunFolder folder;
  folder.report = ReadJsonFile(run_dir / "report.json", "give the output folder of a finished `panicle3d run`");
  const nlohmann::json command =
      folder.report.is_object() ? folder.report.value("command", nlohmann::json()) : nlohmann::json();
  if (command != "run") {
    ThrowInputError("{}: not a report of `panicle3d run` (command {}); give a run's output folder",
                    (run_dir / "report.json").string(), command.dump());
  }
  folder.srm = ReadPly(run_dir / "SRM.ply");
  folder.ssrm = ReadPly(run_dir / "SSRM.ply");
  folder.pm = ReadPly(run_dir / "PM.ply");
  folder.spm = ReadPly(run_dir / "SPM.ply");
  if (fs::exists(run_dir / "panicles.csv")) folder.panicles = traits::ReadPanicleTable(run_dir / "panicles.csv");
  return folder;
}

PlantReportData PlantData(const RunFolder& folder, const fs::path& run_dir) {
  PlantReportData data;
  data.title = PlantTitle(folder.report);
  data.report = folder.report;
  data.srm = &folder.srm;
  data.ssrm = &folder.ssrm;
  data.pm = &folder.pm;
  data.spm = &folder.spm;
  data.panicles = folder.panicles;
  data.views = RunStripViews(folder.report, run_dir);
  return data;
}

std::string PlantReportHtml(const PlantReportData& data, const ReportOptions& options, ReportResult* result) {
  options.Check();
  // PM last, so that it and a highlighted panicle draw over the surface clouds; the
  // colours are for clouds without their own (an SSRM or PM from elsewhere).
  const PackedClouds packed = PackClouds({{"SRM", data.srm, false, "#8a9a8c", false},
                                          {"SSRM", data.ssrm, true, "#7a9a5a", false},
                                          {"SPM", data.spm, false, "#e0b030", false},
                                          {"PM", data.pm, true, "#e0c020", true}},
                                         std::size_t(options.max_points));
  const std::vector<StripImage> strip = RenderStrip(StripChoice(data.views, options.views), options);
  std::vector<std::string> notes = data.notes;
  for (const StripImage& s : strip) {
    if (!s.note.empty()) notes.push_back(s.name + ": " + s.note);
  }
  const nlohmann::json page_data = {
      {"clouds", packed.specs},
      {"origin_mm", {packed.origin_mm.x(), packed.origin_mm.y(), packed.origin_mm.z()}},
      {"step_mm", packed.step_mm},
      {"bbox_min_mm", {packed.bbox_min_mm.x(), packed.bbox_min_mm.y(), packed.bbox_min_mm.z()}},
      {"bbox_max_mm", {packed.bbox_max_mm.x(), packed.bbox_max_mm.y(), packed.bbox_max_mm.z()}}};
  Page page;
  page.title = "panicle3d: " + data.title;
  page.body =
      fmt::format("<header><h1>{}</h1><p>{} views of {}, {} voting · {} panicles · panicle3d {}</p></header>\n<main>\n",
                  Escape(data.title), data.report.value("/counts/views"_json_pointer, 0),
                  Escape(OptionPath(data.report, "images")), data.report.value("/counts/voting_views"_json_pointer, 0),
                  data.panicles.size(), Escape(data.report.value("version", std::string("?"))));
  page.body += WarningsSection(Warnings(data.report), notes);
  page.body += ViewerSection(packed);
  page.body += TraitsSection(data.report.value("traits", nlohmann::json::object()), data.panicles);
  page.body += StripSection(strip);
  page.body += RunSection(data.report);
  page.body += OptionsSection(data.report);
  page.body += "</main>\n<script type=\"application/json\" id=\"p3d-data\">" + ScriptJson(page_data) + "</script>\n";
  page.scripts = {"three.min.js", "OrbitControls.js", "plant_report.js"};
  result->points_total = packed.total;
  result->points_shown = packed.shown;
  result->notes = notes;
  return PageHtml(page);
}

ReportResult WritePlantReport(const fs::path& path, const PlantReportData& data, const ReportOptions& options) {
  ReportResult result;
  const std::string html = PlantReportHtml(data, options, &result);
  WriteBytesAtomically(path, html);
  result.path = path;
  result.bytes = html.size();
  return result;
}

}  // namespace panicle3d::report
