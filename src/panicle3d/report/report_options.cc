#include "panicle3d/report/report_options.h"

namespace panicle3d::report {

void ReportOptions::Declare(OptionSet& set) {
  set.Int("max_points", &max_points, "points the 3D viewer holds, all clouds together (more are thinned evenly)")
      .Range(1000, 5000000);
  set.Int("views", &views, "voting views shown in the strip, evenly spaced (0: none)").Range(0, 90);
  set.Int("view_width", &view_width, "width of each view in the strip, pixels").Range(64, 2000);
  set.Int("jpeg_quality", &jpeg_quality, "JPEG quality of the strip's images").Range(10, 100);
}

void ReportOptions::Check() const { CheckDeclaredRanges(*this); }

}  // namespace panicle3d::report
