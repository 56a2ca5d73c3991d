#pragma once
// Panicle instances: every PM voxel gets the id of the panicle it belongs to, so that
// panicles which touch, cross or interleave are measured one by one.
//
// A rice panicle leaves the top of its culm at the neck. So the necks seed the instances:
// 1. Entry contacts: PM voxels with a non-PM SRM voxel among their nine lower neighbours.
// 2. A contact is a culm top when the non-PM voxels reached from it within
//    `culm_probe_mm` (breadth first through non-PM voxels) are elongated (principal
//    spreads: 1 - second/first >= `culm_linearity`), round in section (third/second >=
//    `culm_roundness`: a flag leaf rising to a panicle is flat), near the turntable
//    axis's direction (within `culm_tilt_deg`), and lie below the contact (their centroid
//    at least a quarter of the probe lower): a culm ends at its neck, where a culm passing
//    a panicle runs on above it. Culm tops in 26-connected clusters are necks; necks
//    closer than `neck_merge_mm` are one. A neck stays one when the plant below it runs on
//    down, through non-PM voxels within `culm_depth_mm` of it, at least three quarters of
//    that depth: a stretch of plant between two pieces of PM (part of a panicle the 2D
//    masks missed) looks like a culm top but ends.
// 3. A rachis starts by continuing its culm: each neck first claims the PM cells on its
//    culm's axis (the main axis of the plant probed below it) up to `head_start_mm`, or
//    to the first gap of more than `bridge_mm`.
//    Then each PM voxel joins the neck nearest along the PM (multi-source geodesic, chamfer
//    distances of voxel_geodesic.h), on cells of `bridge_mm` (voxel_cells.h) so that the
//    pieces SFS leaves of thin branches stay with their panicle: touching or crossing
//    panicles split where their geodesic fronts meet.
// 4. PM parts no neck reaches become panicles of their own, seeded at their lowest
//    cell, when at least `min_volume_mm3`; smaller pieces, and smaller instances, join
//    the instance they touch most, or, touching none, the nearest one (when no instance
//    is that large, all stay).
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "panicle3d/carving/occupancy.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::traits {

struct PanicleInstanceOptions {
  double culm_probe_mm = 15.0;
  double culm_linearity = 0.6;
  double culm_roundness = 0.3;
  double culm_tilt_deg = 40.0;
  double neck_merge_mm = 10.0;
  double culm_depth_mm = 40.0;
  double head_start_mm = 90.0;
  double bridge_mm = 4.0;
  double min_volume_mm3 = 3000.0;
  void Declare(OptionSet& set);
  void Check() const;
};

struct PanicleInstances {
  std::vector<std::uint32_t> srm_panicle;  // per SRM voxel: 0 outside the PM, else 1..count
  std::uint32_t count = 0;
  // Per panicle k (element k - 1): the SRM positions of its neck's voxels (those of its
  // neck cluster in cells it kept, else those of its lowest cell) and their centroid, mm.
  std::vector<std::vector<std::uint32_t>> neck_voxels;
  std::vector<Eigen::Vector3d> neck_mm;
  std::uint32_t seeded = 0;  // instances grown from a neck (the rest: unseeded PM parts)
};

// `srm_is_panicle`: per SRM voxel, member of the PM. Ids follow the index of each
// instance's lowest cell (z, then y, then x), so they are deterministic.
PanicleInstances SeparatePanicles(const carving::Occupancy& srm, const std::vector<std::uint8_t>& srm_is_panicle,
                                  const PanicleInstanceOptions& options = {});

}  // namespace panicle3d::traits
