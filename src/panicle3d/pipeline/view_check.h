#pragma once
// The reconstruction's view-consistency check (carving/view_consistency.h) as run and
// reconstruct apply it: each view measured against the SRM and SSRM, the inconsistent
// ones named in warnings, and what report.json records.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/sole_carving.h"
#include "panicle3d/carving/view_consistency.h"
#include "panicle3d/surface/ssrm.h"

namespace panicle3d::pipeline {

struct ViewCheck {
  carving::ViewCheckOptions options;
  std::vector<carving::ViewMeasures> measures;  // every view, capture order
  carving::ViewConsistency consistency;
  std::vector<std::string> dropped;  // views carved without, with drop_inconsistent
};

// `alone` from carving::CountSoleCarving and `ssrm` from surface::ColourSurface, both over
// `views`; one warning per inconsistent view.
ViewCheck CheckViews(const std::vector<carving::CarvingView>& views, const carving::SoleCarving& alone,
                     const surface::SurfaceModel& ssrm, std::uint64_t srm_voxels,
                     const carving::ViewCheckOptions& options, std::vector<std::string>* warnings);

// report.json's "view_consistency" (docs/formats.md#report-json).
nlohmann::json ViewCheckJson(const ViewCheck& check);

}  // namespace panicle3d::pipeline
