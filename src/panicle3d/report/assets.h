#pragma once
// The files a report inlines (src/panicle3d/report/assets/ and Debian's three.js),
// embedded at build time by cmake/embed_report_assets.cmake.
#include <string_view>

namespace panicle3d::report {

// "three.min.js", "OrbitControls.js", "plant_report.js", "batch_report.js" or
// "report.css"; InternalError for any other name.
std::string_view ReportAsset(std::string_view name);

}  // namespace panicle3d::report
