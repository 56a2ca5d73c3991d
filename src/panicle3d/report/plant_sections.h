#pragma once
// The sections of a plant report, each a piece of HTML (plant_report.cc puts them in order).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "panicle3d/report/cloud_payload.h"
#include "panicle3d/report/view_strip.h"
#include "panicle3d/traits/panicle_traits.h"

namespace panicle3d::report {

// The warnings of report.json and the page's own notes, at the top where they are seen.
std::string WarningsSection(const std::vector<std::string>& warnings, const std::vector<std::string>& notes);
// The 3D viewer, its controls (a toggle per cloud, point size, reset) and the packed clouds.
std::string ViewerSection(const PackedClouds& packed);
// Plant traits (report.json `traits`) and one clickable row per panicle.
std::string TraitsSection(const nlohmann::json& traits, const std::vector<traits::PanicleTraits>& panicles);
std::string StripSection(const std::vector<StripImage>& strip);
// Stage timings as bars, peak memory and the counts.
std::string RunSection(const nlohmann::json& report);
// Every resolved option with its value, and how many input files report.json checksums.
std::string OptionsSection(const nlohmann::json& report);

}  // namespace panicle3d::report
