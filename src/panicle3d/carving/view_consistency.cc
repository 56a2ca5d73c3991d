#include "panicle3d/carving/view_consistency.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"
#include "panicle3d/core/statistics.h"

namespace panicle3d::carving {

void ViewCheckOptions::Declare(OptionSet& set) {
  set.Number("inconsistent_view_z", &max_z,
             "robust z-score above which a view counts as inconsistent with the others (0: no check)")
      .Range(0, 1e6);
  set.Flag("drop_inconsistent_views", &drop_inconsistent,
           "carve again without the views found inconsistent, and record which were dropped");
}

void ViewCheckOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (drop_inconsistent && max_z == 0) {
    ThrowOptionError("drop_inconsistent_views", "needs the check: give `inconsistent_view_z` above 0");
  }
}

namespace {

// Robust z-scores of `values` over the entries where `counted` is set (others get 0).
std::vector<double> RobustZ(const std::vector<double>& values, const std::vector<bool>& counted, double floor) {
  std::vector<double> sample;
  for (std::size_t v = 0; v < values.size(); ++v) {
    if (counted[v]) sample.push_back(values[v]);
  }
  const double median = Median(sample);
  for (double& x : sample) x = std::abs(x - median);
  const double scale = std::max(1.4826 * Median(sample), floor);
  std::vector<double> z(values.size(), 0.0);
  for (std::size_t v = 0; v < values.size(); ++v) {
    if (counted[v]) z[v] = (values[v] - median) / scale;
  }
  return z;
}

}  // namespace

ViewConsistency AssessViews(const std::vector<ViewMeasures>& measures, std::uint64_t srm_voxels,
                            const ViewCheckOptions& options) {
  ViewConsistency result;
  result.views.resize(measures.size());
  std::vector<bool> counted(measures.size(), false);
  std::vector<double> unexplained(measures.size(), 0.0), alone(measures.size(), 0.0);
  std::size_t checked = 0;
  for (std::size_t v = 0; v < measures.size(); ++v) {
    const ViewMeasures& m = measures[v];
    ViewAssessment& a = result.views[v];
    if (m.silhouette_pixels > 0) a.unexplained_share = double(m.unexplained_pixels) / double(m.silhouette_pixels);
    a.carved_alone_share = double(m.carved_alone) / double(std::max<std::uint64_t>(srm_voxels, 1));
    unexplained[v] = a.unexplained_share;
    alone[v] = a.carved_alone_share;
    counted[v] = m.silhouette_pixels > 0;
    checked += counted[v];
  }
  if (options.max_z == 0) {
    result.not_assessed = "the check is off (`inconsistent_view_z` 0)";
    return result;
  }
  if (checked < kMinViewsChecked) {
    result.not_assessed =
        fmt::format("{} views with silhouette pixels; the check needs at least {}", checked, kMinViewsChecked);
    return result;
  }
  result.assessed = true;
  const std::vector<double> zu = RobustZ(unexplained, counted, kUnexplainedScaleFloor);
  const std::vector<double> za = RobustZ(alone, counted, kCarvedAloneScaleFloor);
  for (std::size_t v = 0; v < measures.size(); ++v) {
    ViewAssessment& a = result.views[v];
    a.unexplained_z = zu[v];
    a.carved_alone_z = za[v];
    const bool alone_flags = a.carved_alone_z > options.max_z && !measures[v].at_turn_edge;
    a.inconsistent = counted[v] && (a.unexplained_z > options.max_z || alone_flags);
    if (a.inconsistent) result.inconsistent.push_back(v);
  }
  return result;
}

std::vector<bool> TurnEdgeViews(const std::vector<CarvingView>& views) {
  const std::size_t n = views.size();
  std::vector<bool> edge(n, false);
  if (n < 3) return edge;
  std::vector<std::pair<double, std::size_t>> azimuth;  // of the optical axis, plant frame
  for (std::size_t v = 0; v < n; ++v) {
    const Eigen::Vector3d d = views[v].rotation().transpose() * Eigen::Vector3d::UnitZ();
    azimuth.emplace_back(std::atan2(d.y(), d.x()), v);
  }
  std::sort(azimuth.begin(), azimuth.end());
  std::vector<double> gap(n);  // gap[k]: from azimuth[k] to the next, around the circle
  for (std::size_t k = 0; k < n; ++k) {
    const double next = k + 1 < n ? azimuth[k + 1].first : azimuth[0].first + 2.0 * M_PI;
    gap[k] = next - azimuth[k].first;
  }
  const double median = Median(gap);
  for (std::size_t k = 0; k < n; ++k) {
    if (!(gap[k] > kTurnGapFactor * median)) continue;
    edge[azimuth[k].second] = true;            // before the gap
    edge[azimuth[(k + 1) % n].second] = true;  // after it
  }
  return edge;
}

std::string InconsistentViewWarning(const ViewMeasures& measures, const ViewAssessment& a,
                                    const ViewCheckOptions& options) {
  std::vector<std::string> findings;
  std::vector<std::string> causes;
  if (a.carved_alone_z > options.max_z) {
    findings.push_back(fmt::format("it alone carves {:.1f} % of the plant (robust z {:.1f})",
                                   100.0 * a.carved_alone_share, a.carved_alone_z));
    causes.push_back("a wrong capture time or angle, a moved camera");
  }
  if (a.unexplained_z > options.max_z) {
    findings.push_back(fmt::format("{:.1f} % of its silhouette is not confirmed by the other views (robust z {:.1f})",
                                   100.0 * a.unexplained_share, a.unexplained_z));
    causes.push_back("something else in the frame (a hand, a label)");
  }
  causes.push_back("a plant that moved or a damaged image");
  return fmt::format("{}: inconsistent with the other views: {}; likely {}; check the photo and its capture time, "
                     "or give `drop_inconsistent_views`",
                     measures.name, fmt::join(findings, " and "), fmt::join(causes, ", "));
}

}  // namespace panicle3d::carving
