#pragma once
// The reconstruction stage (paper sections 2.5-2.6) wired end to end: images (decoded at
// a reduced resolution the voxel size allows) -> silhouettes (computed, or read from a
// folder) -> hierarchical SFS (SRM) -> first-hit surface colouring (SSRM). `run` reuses
// it and gets every view's per-pixel first-hit voxels through `on_view_hits`.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/occupancy.h"
#include "panicle3d/carving/sfs.h"
#include "panicle3d/core/progress.h"
#include "panicle3d/core/rig.h"
#include "panicle3d/core/view_source.h"
#include "panicle3d/silhouette/silhouette.h"
#include "panicle3d/surface/ssrm.h"

namespace panicle3d::pipeline {

struct ReconstructOptions {
  std::filesystem::path images_dir;        // --images
  std::filesystem::path rig_path;          // --rig rig.yml (DESIGN.md)
  ViewSourceOptions views;                 // --timestamps | --angles-file | --views-evenly
  // --silhouettes: masks <stem>.png at the images' full size; empty (default): computed
  // from the images with `segmentation`.
  std::filesystem::path silhouettes_dir;
  silhouette::SilhouetteOptions segmentation;  // default eq1 with m = 80 (paper)
  // When silhouettes are computed: also write each view's full-resolution mask here as
  // <stem>.png (what `run` delivers), from the same decode that feeds SFS and SSRM
  // (empty = do not write).
  std::filesystem::path write_silhouettes_dir;
  std::filesystem::path background;            // --background, for --method background
  // --decode-reduction: 1, 2, 4 or 8; 0 (default) picks the largest one at which a voxel
  // still spans sqrt(2) px at the far side of the grid (surface::ChooseDecodeReduction).
  int decode_reduction = 0;
  carving::SfsOptions sfs;   // grid (DESIGN.md default 1 mm) and carving details
  // Memory the stage may use; 0 (default) = 3/4 of the machine's physical memory.
  std::uint64_t memory_budget_bytes = 0;

  void Check() const;
  // The files and folders the stage reads, which no output may replace.
  std::vector<std::filesystem::path> InputPaths() const;
};

struct StageTime {
  std::string name;
  double seconds = 0;
};

struct ReconstructResult {
  Rig rig;                              // as read
  int decode_reduction = 1;             // used
  std::vector<std::string> view_names;  // image file names, capture order
  carving::Occupancy srm;
  surface::SurfaceModel ssrm;
  std::vector<StageTime> stages;        // decode (includes silhouettes), sfs, ssrm
  std::vector<std::string> warnings;
};

// Depth (mm) of the grid corner farthest from the camera over all views: the worst
// case for how many pixels a voxel spans.
double MaxGridDepth(const Rig& rig, const std::vector<PosedView>& views, const VoxelGrid& grid);

ReconstructResult Reconstruct(const ReconstructOptions& options, const ProgressCallback& progress = {},
                              const surface::FirstHitCallback& on_view_hits = {});

// Views at 1/reduction resolution with the camera scaled to match (carving::ReduceCamera);
// `colours` (if not null) receives each view's silhouette pixel colours. Shared by
// Reconstruct and the benchmark.
struct LoadedViews {
  std::vector<carving::CarvingView> views;
  std::vector<std::vector<surface::Rgb>> colours;
};
LoadedViews LoadViews(const ReconstructOptions& options, const Rig& rig, const std::vector<PosedView>& posed,
                      int reduction, const ProgressCallback& progress = {});

// Writes SRM.ply, SSRM.ply and report.json into a temporary sibling of out_dir, then
// renames it to out_dir (replacing an existing folder only when overwrite is set).
// `inputs` (ReconstructOptions::InputPaths) must not be out_dir or inside it.
void WriteReconstruction(const std::filesystem::path& out_dir, bool overwrite, const ReconstructResult& result,
                         const std::string& command, const nlohmann::json& parameters,
                         const std::vector<std::filesystem::path>& inputs);

}  // namespace panicle3d::pipeline
