#include "panicle3d/report/rebuild.h"

#include <nlohmann/json.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/report/batch_report.h"
#include "panicle3d/report/plant_report.h"

namespace panicle3d::report {
namespace fs = std::filesystem;

ReportResult RebuildReport(const fs::path& dir, const ReportOptions& options) {
  options.Check();
  if (!fs::is_directory(dir))
    ThrowInputError("{}: no such folder; give a run's or a batch's output folder", dir.string());
  if (fs::exists(dir / "summary.json")) return WriteBatchReport(dir);
  if (!fs::exists(dir / "report.json")) {
    ThrowInputError("{}: neither report.json (a run) nor summary.json (a batch) is here; give a run's or a batch's "
                    "output folder",
                    dir.string());
  }
  const RunFolder folder = ReadRunFolder(dir);
  // report.json is read as it is: a field of an unexpected type is the file's fault.
  try {
    return WritePlantReport(dir / "report.html", PlantData(folder, dir), options);
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: unexpected content ({}); run the plant again", (dir / "report.json").string(), e.what());
  }
}

}  // namespace panicle3d::report
