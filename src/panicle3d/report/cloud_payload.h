#pragma once
// The clouds of a plant report, thinned to the viewer's budget and packed compactly for
// the page: positions as uint16 steps from a shared origin, then (PM, SPM) panicle ids
// as uint16, then (SSRM, SPM) colours as uint8 red green blue; plant_report.js reads them.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "panicle3d/core/ply.h"

namespace panicle3d::report {

struct ViewerCloud {
  std::string name;                // SRM, SSRM, PM, SPM
  const PointCloud* cloud;         // not owned
  bool visible = true;             // shown when the page opens
  std::string colour;              // "#rrggbb" for a cloud without colours or panicle ids
  bool colour_by_panicle = false;  // paint each panicle instance its own colour
};

struct PackedClouds {
  nlohmann::json specs = nlohmann::json::array();  // per cloud: name, total, shown, flags
  std::vector<std::string> base64;                 // per cloud, the packed points
  Eigen::Vector3d origin_mm = Eigen::Vector3d::Zero(), bbox_min_mm, bbox_max_mm;
  double step_mm = 1;
  std::size_t total = 0, shown = 0;
};

// Indices of `shown` points spread evenly over `total` (every total/shown-th point).
std::vector<std::size_t> EvenSample(std::size_t total, std::size_t shown);

// Each cloud's share of `max_points` in proportion to its size (all of it when the clouds
// fit), every cloud in one quantised frame fine enough (≤ 0.05 mm for a 3 m plant) that
// the viewer shows voxel centres where they are.
PackedClouds PackClouds(const std::vector<ViewerCloud>& clouds, std::size_t max_points);

}  // namespace panicle3d::report
