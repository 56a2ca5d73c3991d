#pragma once
// The reconstruction stage (paper sections 2.5-2.6) wired end to end: images (decoded at
// a reduced resolution the voxel size allows) -> silhouettes (computed, or read from a
// folder) -> hierarchical SFS (SRM) -> first-hit surface colouring (SSRM). `run` reuses
// it and gets every view's per-pixel first-hit voxels through `on_view_hits`.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/occupancy.h"
#include "panicle3d/carving/sfs.h"
#include "panicle3d/carving/view_consistency.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/options.h"
#include "panicle3d/core/progress.h"
#include "panicle3d/core/rig.h"
#include "panicle3d/core/view_source.h"
#include "panicle3d/pipeline/view_check.h"
#include "panicle3d/silhouette/silhouette.h"
#include "panicle3d/surface/ssrm.h"

namespace panicle3d::pipeline {

struct ReconstructOptions {
  std::filesystem::path images_dir;
  std::filesystem::path rig_path;  // rig.yml (docs/formats.md)
  ViewSourceOptions views;         // timestamps, angles file or views evenly spaced
  // Masks <stem>.png at the images' full size; empty (default): computed from the images
  // with `segmentation`.
  std::filesystem::path silhouettes_dir;
  silhouette::SilhouetteOptions segmentation;  // default eq1 with m = 80 (paper)
  // When silhouettes are computed: also write each view's full-resolution mask here as
  // <stem>.png (what `run` delivers), from the same decode that feeds SFS and SSRM
  // (empty = do not write). Set by `run`, not an option.
  std::filesystem::path write_silhouettes_dir;
  std::filesystem::path background;  // photo of the empty booth, for the background method
  // 1 (default), 2, 4 or 8; 0 picks the largest one at which a voxel still spans sqrt(2)
  // px at the far side of the grid (surface::ChooseDecodeReduction). Full resolution is
  // the default because carving at a reduced scale falls well below Jaccard 0.98 against
  // it at every voxel size measured (docs/benchmarks.md#decode-reduction): eq. 1 on a pixel
  // that mixes a thin leaf with the booth is not eq. 1 on the leaf.
  int decode_reduction = 1;
  // Views whose JPEG data libjpeg reports as corrupt are refused (InputError naming the
  // file); true uses them as decoded, with a warning each (ReconstructResult::warnings).
  bool allow_corrupt_images = false;
  carving::SfsOptions sfs;               // grid (default 1 mm voxels) and carving details
  carving::ViewCheckOptions view_check;  // views inconsistent with the others: warned, or dropped
  // Memory the stage may use, GiB; 0 (default) = 3/4 of the machine's physical memory.
  double memory_gb = 0;

  void Declare(OptionSet& set);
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
  std::vector<StageTime> stages;  // decode (includes silhouettes), sfs, view_check, ssrm[, recarve]
  std::vector<std::string> warnings;
  // The views measured against the first carving; with view_check.drop_inconsistent, srm
  // and ssrm come from the views kept.
  ViewCheck view_check;
};

// Depth (mm) of the grid corner farthest from the camera over all views: the worst
// case for how many pixels a voxel spans.
double MaxGridDepth(const Rig& rig, const std::vector<PosedView>& views, const VoxelGrid& grid);

// on_view_hits is called once per view with the first hits of the final SSRM (view
// indices in capture order). When inconsistent views are dropped, the first colouring
// has already delivered its hits: on_recolour is called before the views kept deliver
// theirs again, so the caller can discard the first ones.
ReconstructResult Reconstruct(const ReconstructOptions& options, const ProgressCallback& progress = {},
                              const surface::FirstHitCallback& on_view_hits = {},
                              const std::function<void()>& on_recolour = {});

// Views at 1/reduction resolution with the camera scaled to match (carving::ReduceCamera);
// `colours` (if not null) receives each view's silhouette pixel colours. Shared by
// Reconstruct and the benchmark.
struct LoadedViews {
  std::vector<carving::CarvingView> views;
  std::vector<std::vector<surface::Rgb>> colours;
};
// `accept_corrupt`: with allow_corrupt_images, where the corrupt views are noted.
LoadedViews LoadViews(const ReconstructOptions& options, const Rig& rig, const std::vector<PosedView>& posed,
                      int reduction, const ProgressCallback& progress = {}, CorruptImageLog* accept_corrupt = nullptr);

// `panicle3d reconstruct`: the stage and where its outputs go.
struct ReconstructCommandOptions {
  ReconstructOptions reconstruct;
  std::filesystem::path out_dir;
  bool overwrite = false;  // replace an existing out_dir

  void Declare(OptionSet& set);
  void Check() const;
};

// Reconstruct, then SRM.ply, SSRM.ply and report.json written into a temporary sibling of
// out_dir, renamed to out_dir when complete (replacing an existing folder only when
// overwrite is set). out_dir must not be or hold an input.
ReconstructResult ReconstructAndWrite(const ReconstructCommandOptions& options, const ProgressCallback& progress = {});

// The head of a command's report.json: version, command, the resolved options and the
// checksums of the inputs they name (core/provenance.h); the checksumming's time is
// added to `stages`.
nlohmann::json CommandReport(const std::string& command, const OptionSet& set, std::vector<StageTime>* stages);
nlohmann::json StagesJson(const std::vector<StageTime>& stages);

}  // namespace panicle3d::pipeline
