#pragma once
// `panicle3d report DIR`: rebuilds DIR/report.html from a finished `run` folder (its
// report.json, clouds, panicles.csv and views) or a `batch` folder (its summary.json).
#include <filesystem>

#include "panicle3d/report/report_options.h"

namespace panicle3d::report {

// Throws InputError naming DIR when it is neither a run's nor a batch's output folder.
ReportResult RebuildReport(const std::filesystem::path& dir, const ReportOptions& options = {});

}  // namespace panicle3d::report
