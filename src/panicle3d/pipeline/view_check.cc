#include "panicle3d/pipeline/view_check.h"

#include "panicle3d/core/error.h"

namespace panicle3d::pipeline {

ViewCheck CheckViews(const std::vector<carving::CarvingView>& views, const carving::SoleCarving& alone,
                     const surface::SurfaceModel& ssrm, std::uint64_t srm_voxels,
                     const carving::ViewCheckOptions& options, std::vector<std::string>* warnings) {
  if (alone.carved_alone.size() != views.size() || ssrm.unexplained_pixels.size() != views.size()) {
    ThrowInternalError("CheckViews: {} views but {} sole-carving counts and {} unexplained counts", views.size(),
                       alone.carved_alone.size(), ssrm.unexplained_pixels.size());
  }
  ViewCheck check;
  check.options = options;
  const std::vector<bool> edge = carving::TurnEdgeViews(views);
  for (std::size_t v = 0; v < views.size(); ++v) {
    check.measures.push_back(
        {views[v].name(), views[v].foreground_pixels(), ssrm.unexplained_pixels[v], alone.carved_alone[v], edge[v]});
  }
  check.consistency = carving::AssessViews(check.measures, srm_voxels, options);
  for (const std::size_t v : check.consistency.inconsistent) {
    warnings->push_back(carving::InconsistentViewWarning(check.measures[v], check.consistency.views[v], options));
  }
  return check;
}

nlohmann::json ViewCheckJson(const ViewCheck& check) {
  nlohmann::json j = {{"assessed", check.consistency.assessed}, {"max_z", check.options.max_z}};
  if (!check.consistency.assessed) j["not_assessed"] = check.consistency.not_assessed;
  nlohmann::json views = nlohmann::json::array();
  std::vector<std::string> inconsistent;
  // With the check off nothing was measured (no sole carving), so no view is listed.
  const std::size_t listed = check.options.max_z > 0 ? check.measures.size() : 0;
  for (std::size_t v = 0; v < listed; ++v) {
    const carving::ViewMeasures& m = check.measures[v];
    const carving::ViewAssessment& a = check.consistency.views[v];
    views.push_back({{"name", m.name},
                     {"silhouette_pixels", m.silhouette_pixels},
                     {"unexplained_pixels", m.unexplained_pixels},
                     {"carved_alone_voxels", m.carved_alone},
                     {"unexplained_share", a.unexplained_share},
                     {"carved_alone_share", a.carved_alone_share},
                     {"unexplained_z", a.unexplained_z},
                     {"carved_alone_z", a.carved_alone_z},
                     {"at_turn_edge", m.at_turn_edge},
                     {"inconsistent", a.inconsistent}});
    if (a.inconsistent) inconsistent.push_back(m.name);
  }
  j["views"] = views;
  j["inconsistent"] = inconsistent;
  j["dropped"] = check.dropped;
  return j;
}

}  // namespace panicle3d::pipeline
