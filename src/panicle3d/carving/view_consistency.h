#pragma once
// Views that disagree with the others. After carving, two measures per view:
// - unexplained share: the part of its silhouette whose pixel rays meet no SRM voxel
//   (silhouette the other views do not confirm: a hand or a label in the frame, a plant
//   that moved, a damaged image);
// - carved-alone share: voxels that it alone rejects, per SRM voxel (plant that every
//   other view keeps: a wrong capture time or angle, a shifted camera, a damaged image).
// A view is inconsistent when one of them lies far above the other views', as a robust
// z-score: (x - median) / max(1.4826 MAD, floor). The floors keep views that agree to
// within a few percent from being flagged for tiny differences when the MAD is near zero.
// A view at the edge of a gap in the turn (the first or last of a partial turn) sees parts
// of the plant that no other view sees and so carves more on its own: its carved-alone
// share is reported but does not flag it.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "panicle3d/carving/carving_view.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::carving {

struct ViewCheckOptions {
  // Robust z-score above which a view is inconsistent; 0 turns the check off. Clean
  // simulated plants stayed below it, the largest by a margin of 1.6x
  // (docs/benchmarks.md#view-consistency).
  double max_z = 6;
  bool drop_inconsistent = false;  // carve again without the inconsistent views

  void Declare(OptionSet& set);
  void Check() const;
};

// The scale floors of the z-scores, as shares.
inline constexpr double kUnexplainedScaleFloor = 0.01;
inline constexpr double kCarvedAloneScaleFloor = 0.005;
// The check needs this many views with silhouette pixels for its medians to mean much.
inline constexpr std::size_t kMinViewsChecked = 6;

struct ViewMeasures {
  std::string name;
  std::uint64_t silhouette_pixels = 0;
  std::uint64_t unexplained_pixels = 0;
  std::uint64_t carved_alone = 0;  // voxels
  bool at_turn_edge = false;       // next to a gap in the turn (TurnEdgeViews)
};

// Views next to a gap in the turn: an angular gap (between the views' viewing directions
// about the turntable axis, z) wider than kTurnGapFactor times the median gap. None for
// views spread evenly over a full turn; the first and last of a partial turn.
inline constexpr double kTurnGapFactor = 3.0;
std::vector<bool> TurnEdgeViews(const std::vector<CarvingView>& views);

struct ViewAssessment {
  double unexplained_share = 0;   // of its silhouette pixels
  double carved_alone_share = 0;  // per SRM voxel
  double unexplained_z = 0, carved_alone_z = 0;
  bool inconsistent = false;
};

struct ViewConsistency {
  bool assessed = false;
  std::string not_assessed;               // why, when not assessed
  std::vector<ViewAssessment> views;      // aligned with the measures
  std::vector<std::size_t> inconsistent;  // indices, ascending
};

// Views without silhouette pixels (already warned about) are measured but neither enter
// the medians nor get flagged.
ViewConsistency AssessViews(const std::vector<ViewMeasures>& measures, std::uint64_t srm_voxels,
                            const ViewCheckOptions& options);

// One line naming the view, what is off and the likely cause.
std::string InconsistentViewWarning(const ViewMeasures& measures, const ViewAssessment& assessment,
                                    const ViewCheckOptions& options);

}  // namespace panicle3d::carving
