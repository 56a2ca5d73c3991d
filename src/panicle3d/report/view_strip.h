#pragma once
// The strip of voting views in a plant report: each view small, with its silhouette's
// outline and its 2D panicle mask laid over it, so a bad silhouette or a missed panicle
// shows at a glance.
#include <filesystem>
#include <string>
#include <vector>

#include "panicle3d/report/report_options.h"

namespace panicle3d::report {

struct StripView {
  std::string name;                    // the image's file name
  std::filesystem::path image;         // the photo
  std::filesystem::path silhouette;    // its plant mask, or empty when there is none
  std::filesystem::path panicle_mask;  // its 2D panicle mask, or empty
};

struct StripImage {
  std::string name;
  std::string jpeg_base64;  // empty when the view could not be read (see note)
  int width = 0, height = 0;
  std::string note;  // why a layer or the view is missing
};

// One image per view, `options.view_width` wide (never wider than the photo), read in
// parallel at the coarsest JPEG decode scale that is wide enough. A view that cannot be
// read gives a note instead of an image: the report still shows everything else.
std::vector<StripImage> RenderStrip(const std::vector<StripView>& views, const ReportOptions& options);

}  // namespace panicle3d::report
