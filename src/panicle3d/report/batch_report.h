#pragma once
// OUT/report.html of `batch` (docs/formats.md#report-html): one row per plant (status,
// views, traits, seconds) to sort and filter, the failed plants with their reasons, a
// histogram per trait across the population, a scatter of two traits chosen from two
// lists, and links to the plants' own reports.
#include <filesystem>

#include <nlohmann/json.hpp>

#include "panicle3d/report/report_options.h"

namespace panicle3d::report {

// The page for the batch folder `batch_dir`, from its summary.json (as batch writes it).
std::string BatchReportHtml(const nlohmann::json& summary, const std::filesystem::path& batch_dir,
                            ReportResult* result);

// Reads `batch_dir`/summary.json and writes `batch_dir`/report.html atomically. Throws
// InputError naming the file when summary.json is missing or not a batch summary.
ReportResult WriteBatchReport(const std::filesystem::path& batch_dir);

}  // namespace panicle3d::report
