#pragma once
// A procedural potted rice plant built from convex primitives (see primitives.h), in
// the plant frame P of docs/formats.md#units-and-frames (mm, z up the turntable axis,
// origin on the axis at the table top).
#include <cstdint>
#include <string>
#include <vector>

#include "panicle3d/simulation/primitives.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::simulation {

enum class GrowthStage { kFlowering, kMature };

std::string ToString(GrowthStage stage);  // "flowering" | "mature", as the `stage` option spells it

struct PlantOptions {
  std::uint64_t seed = 1;
  GrowthStage stage = GrowthStage::kFlowering;
  // Tiller count is drawn uniformly from [min_tillers, max_tillers] (rice: 10-40).
  int min_tillers = 10;
  int max_tillers = 40;
  double pot_radius_mm = 110.0;
  double pot_height_mm = 160.0;  // soil surface height above the table
  double turntable_radius_mm = 300.0;
  // Real blades are ~0.3 mm thick; 1 mm (one voxel) keeps the truth voxelisation of a
  // blade free of holes at the default grid while changing its images by < 1 px.
  double leaf_thickness_mm = 1.0;
  // Radius of the finest branches; below ~0.7 mm a 1 mm grid samples a branch too
  // sparsely to be seen as connected.
  double branch_radius_mm = 0.7;
  // Whole plant scale (1 = a typical 0.7-0.8 m tall plant).
  double scale = 1.0;

  // Everything but seed and stage, which `simulate` declares once for the whole data set.
  void Declare(OptionSet& set);
  void Check() const;
};

// One simulated panicle as the generator built it, in the plant frame (mm).
struct PanicleRecord {
  int id = 0;                           // 1-based; Primitive::panicle of its organs
  std::vector<Eigen::Vector3d> rachis;  // the rachis axis, from the neck (where it leaves its culm) to the tip
  int primary_branches = 0;
  int grains = 0;

  const Eigen::Vector3d& Neck() const { return rachis.front(); }
  const Eigen::Vector3d& Tip() const { return rachis.back(); }
  double LengthMm() const;  // along the rachis
};

struct PlantModel {
  std::vector<Primitive> primitives;           // plant organs, then pot and turntable
  std::vector<PanicleRecord> panicle_records;  // panicle_records[k - 1] has id k
  int tillers = 0;
  int leaves = 0;
  int panicles = 0;
  int grains = 0;
  double top_z_mm = 0;       // highest point of the plant
  double max_radius_mm = 0;  // farthest distance of a plant point from the axis
};

PlantModel GeneratePlant(const PlantOptions& options);

}  // namespace panicle3d::simulation
