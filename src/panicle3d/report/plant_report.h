#pragma once
// OUT/report.html of `run` (docs/formats.md#report-html): one self-contained page with the
// plant in 3D (SSRM in its colours, each panicle instance in its own colour), its traits
// per plant and per panicle, a strip of voting views with their masks, the stage timings,
// peak memory, the resolved options and the warnings.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "panicle3d/core/ply.h"
#include "panicle3d/report/report_options.h"
#include "panicle3d/report/view_strip.h"
#include "panicle3d/traits/panicle_traits.h"

namespace panicle3d::report {

// What a plant report shows; the clouds are the caller's (in memory in `run`, read from
// the folder by ReadRunFolder).
struct PlantReportData {
  std::string title;      // the plant (PlantTitle)
  nlohmann::json report;  // report.json of `run`
  const PointCloud *srm = nullptr, *ssrm = nullptr, *pm = nullptr, *spm = nullptr;
  std::vector<traits::PanicleTraits> panicles;
  std::vector<StripView> views;    // every voting view; the strip shows options.views of them
  std::vector<std::string> notes;  // what the page cannot show, and why
};

// The plant's name as its photos' folder gives it: that folder's name, or its parent's
// when it is called `images` (ROOT/<plant>/images, as `batch` and the simulator lay out).
std::string PlantTitle(const nlohmann::json& report);

// The voting views of a `run` folder with their silhouettes and 2D panicle masks: the
// images from report.json's `images`, the masks given to the run or else those it wrote
// under `run_dir`/masks/.
std::vector<StripView> RunStripViews(const nlohmann::json& report, const std::filesystem::path& run_dir);

// The folder's clouds, tables and views, read for `panicle3d report RUN_DIR`. Throws
// InputError naming the file when report.json is missing, not a `run` report, or a cloud or
// panicles.csv cannot be read.
struct RunFolder {
  nlohmann::json report;
  PointCloud srm, ssrm, pm, spm;
  std::vector<traits::PanicleTraits> panicles;
};
RunFolder ReadRunFolder(const std::filesystem::path& run_dir);
PlantReportData PlantData(const RunFolder& folder, const std::filesystem::path& run_dir);

// The page's HTML; `result` gets the point counts and notes.
std::string PlantReportHtml(const PlantReportData& data, const ReportOptions& options, ReportResult* result);

// Writes the page to `path` atomically.
ReportResult WritePlantReport(const std::filesystem::path& path, const PlantReportData& data,
                              const ReportOptions& options);

}  // namespace panicle3d::report
