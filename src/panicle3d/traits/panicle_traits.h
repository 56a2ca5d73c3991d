#pragma once
// Traits of each panicle instance (panicle_instances.h), in the plant frame (mm).
//
// - Neck (base): the centroid of the instance's neck voxels (panicle_instances.h). Tip:
//   its voxel farthest from the neck along the panicle (26-neighbour chamfer geodesic
//   inside the instance).
// - Skeleton: the voxels reached from the neck are cut into level sets of geodesic
//   distance, `level_set_mm` thick, and each level set into connected pieces; a piece is
//   linked to the piece of the level set below it that it touches most (Reeb graph of the
//   geodesic distance). The rachis is the chain of pieces from the tip down to the neck,
//   and its length runs through their centroids: the centroid of a cross-section lies on
//   the axis, where a shortest path would cut the inside of every bend. The centroids
//   swing from side to side as branches join and leave a level set, so the polyline is
//   smoothed (`rachis_smoothing` passes of weights 1/4, 1/2, 1/4, ends fixed) first.
// - Primary branches: the subtrees that leave the rachis chain and reach at least
//   `min_branch_mm` beyond it; a secondary branch stays inside its primary's subtree.
// - Volume: voxels x voxel volume. Convex hull: of the voxel centres reached from the neck.
// - Droop: the angle between the neck-to-tip chord and the turntable axis (0 upright, 90
//   level, more when the panicle hangs).
// - Colour: the mean of the panicle's SPM voxels (the SSRM's first-hit colours), and
//   greenness (2G - R - B) / (R + G + B), high at flowering, low when ripe.
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "panicle3d/carving/occupancy.h"
#include "panicle3d/traits/panicle_instances.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::traits {

struct PanicleTraitOptions {
  PanicleInstanceOptions instances;
  double level_set_mm = 8.0;
  double min_branch_mm = 12.0;
  int rachis_smoothing = 16;
  void Declare(OptionSet& set);
  void Check() const;
};

struct PanicleTraits {
  std::uint32_t panicle = 0;
  std::uint64_t voxels = 0;
  double volume_mm3 = 0, length_mm = 0, convex_hull_mm3 = 0, droop_deg = 0;
  Eigen::Vector3d base_mm = Eigen::Vector3d::Zero(), tip_mm = Eigen::Vector3d::Zero();
  int primary_branches = 0;
  std::uint64_t surface_voxels = 0;               // SPM voxels the colour is the mean of
  Eigen::Vector3d rgb = Eigen::Vector3d::Zero();  // mean red, green, blue (0-255); NaN without surface voxels
  double greenness = 0;                           // NaN without surface voxels
  std::vector<Eigen::Vector3d> rachis_mm;         // the skeleton polyline, neck to tip
};

// Per-plant summary of the panicles' traits (report.json `traits`); the means are NaN
// for a plant without panicles.
struct PlantPanicleSummary {
  std::uint32_t panicle_count = 0;
  double mean_length_mm = 0, sd_length_mm = 0, total_volume_mm3 = 0, mean_volume_mm3 = 0;
  double mean_primary_branches = 0, mean_droop_deg = 0, mean_greenness = 0, total_convex_hull_mm3 = 0;
};

struct SurfaceColours {
  const std::vector<std::uint64_t>* indices = nullptr;                // the SSRM's, ascending
  const std::vector<std::array<std::uint8_t, 3>>* colours = nullptr;  // red green blue per SSRM voxel
};

// One record per instance, panicle 1..count in order. `srm` and `instances` as given to
// and returned by SeparatePanicles.
std::vector<PanicleTraits> MeasurePanicles(const carving::Occupancy& srm, const PanicleInstances& instances,
                                           const SurfaceColours& surface, const PanicleTraitOptions& options = {});

PlantPanicleSummary SummarisePanicles(const std::vector<PanicleTraits>& panicles);

// Angle between the neck-to-tip chord and the turntable axis, degrees (0 when they coincide).
double DroopDeg(const Eigen::Vector3d& base, const Eigen::Vector3d& tip);

}  // namespace panicle3d::traits
