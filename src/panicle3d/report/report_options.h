#pragma once
// How a report.html is drawn (docs/formats.md#report-html): the same for `run`, `batch`
// and `panicle3d report`, which rebuilds one from a finished folder.
#include <filesystem>

#include "panicle3d/core/options.h"

namespace panicle3d::report {

struct ReportOptions {
  // Points the 3D viewer holds, all clouds together; larger clouds are thinned evenly
  // (every k-th voxel) and the report says so. Bounded so the page stays small and quick
  // at paper scale.
  int max_points = 500000;
  int views = 6;          // voting views in the strip, evenly spaced
  int view_width = 480;   // width of each view in the strip, pixels
  int jpeg_quality = 80;  // of the strip's images

  void Declare(OptionSet& set);
  void Check() const;
};

struct ReportResult {
  std::filesystem::path path;  // the report.html written
  std::size_t bytes = 0;
  std::size_t points_total = 0, points_shown = 0;  // in the viewer (plant reports)
  bool batch = false;                              // a batch's page, not a plant's
  std::size_t rows = 0;                            // plants (batch reports)
  std::vector<std::string> notes;                  // what the report could not show, and why
};

}  // namespace panicle3d::report
