#pragma once
// `panicle3d run`: the whole Panicle-3D method for one plant. Silhouettes (eq. 1) -> 2D
// panicle masks of the voting views (SegNet, or ready-made masks) -> SFS (SRM) -> first-hit
// colouring (SSRM), whose first hits also cast the panicle votes -> VCCS supervoxels ->
// coarse + internal classification -> PM and SPM -> panicle instances and their traits
// (panicles.csv). All outputs land in one folder,
// renamed into place when complete.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "panicle3d/core/progress.h"
#include "panicle3d/pipeline/reconstruct.h"
#include "panicle3d/segmentation3d/panicle_segmentation.h"
#include "panicle3d/traits/panicle_traits.h"

namespace panicle3d::pipeline {

struct RunOptions {
  ReconstructOptions reconstruct;           // images, rig, views, silhouettes, grid (SFS always uses all views)
  std::filesystem::path model_path;         // SegNet for the 2D panicle masks
  std::filesystem::path panicle_masks_dir;  // ready-made <stem>.png masks instead of the model
  // SegmentOptions::panicle_threshold for the voting masks; 0.5 is the net's arg-max. The
  // paper's mask-point rule wants precise masks (a higher threshold helps it); the default
  // majority rule pools votes and weighs both kinds of error alike (docs/benchmarks.md).
  double panicle_threshold = 0.5;
  int panicle_views = 0;                                    // N evenly spaced voting views; 0 = all (paper: 90)
  std::vector<std::string> panicle_view_list;               // voting views by image file name
  segmentation3d::PanicleSegmentationOptions segmentation;  // VCCS + classification
  traits::PanicleTraitOptions traits;                       // panicle instances and their traits
  bool write_xyz = false;                                   // also SRM.xyz ... SPM.xyz text coordinate lists
  std::filesystem::path out_dir;
  bool overwrite = false;  // replace an existing out_dir
  // Other files the caller reads around the run (the CLI's --truth): out_dir must not be
  // or hold them, as for the inputs above. Not an option: it changes no output.
  std::vector<std::filesystem::path> other_inputs;

  void Declare(OptionSet& set);
  void Check() const;
};

struct RunResult {
  std::size_t views = 0, voting_views = 0;
  std::size_t srm = 0, ssrm = 0, pm = 0, spm = 0, mask_points = 0;
  std::uint32_t supervoxels = 0;
  // Traits for population tables: the SRM's vertical extent (bottom face of its lowest
  // voxel to top face of its highest, i.e. along the turntable axis) and the PM's volume
  // (voxel count x voxel volume). 0 when the model is empty.
  double height_mm = 0, panicle_volume_mm3 = 0;
  std::vector<traits::PanicleTraits> panicles;  // one per panicle instance (OUT/panicles.csv)
  std::vector<StageTime> stages;
  std::vector<std::string> warnings;
  nlohmann::json report;  // what report.json holds
};

// Evenly spaced voting views: indices round(k * views / n), k = 0..n-1.
std::vector<std::size_t> EvenlySpacedViews(std::size_t views, std::size_t n);

// Writes OUT/report.json with the resolved options and input checksums (CommandReport).
RunResult RunPipeline(const RunOptions& options, const ProgressCallback& progress = {});

}  // namespace panicle3d::pipeline
