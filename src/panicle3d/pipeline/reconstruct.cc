#include "panicle3d/pipeline/reconstruct.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>

#include "panicle3d/carving/reduced_camera.h"
#include "panicle3d/carving/sole_carving.h"
#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/core/options.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/core/provenance.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/core/staging_directory.h"
#include "panicle3d/pipeline/peak_rss.h"

namespace panicle3d::pipeline {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

std::uint64_t PhysicalMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? std::uint64_t(pages) * std::uint64_t(page) : (std::uint64_t(8) << 30);
}

double GiB(double bytes) { return bytes / double(1ull << 30); }

}  // namespace

double MaxGridDepth(const Rig& rig, const std::vector<PosedView>& views, const VoxelGrid& grid) {
  double max_depth = 0;
  const Eigen::Vector3d size = grid.dims.cast<double>() * grid.voxel_mm;
  for (const PosedView& view : views) {
    const Eigen::Isometry3d pose = rig.CameraFromPlant(view.theta_deg);
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner =
          grid.origin_mm + Eigen::Vector3d((c & 1) ? size.x() : 0, (c & 2) ? size.y() : 0, (c & 4) ? size.z() : 0);
      max_depth = std::max(max_depth, (pose * corner).z());
    }
  }
  return max_depth;
}

namespace {

// Whether any part of the grid's box can project into the view's image (padded by a tenth
// on each side for the lens distortion this pinhole test leaves out). The box is clipped to
// the space in front of the camera: its corners there and where its edges cross the near
// plane bound what the camera can see of it.
bool SeesGrid(const carving::CarvingView& view, const VoxelGrid& grid) {
  constexpr double kNear = 1e-3;  // mm
  std::array<Eigen::Vector3d, 8> q;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner =
        grid.origin_mm +
        Eigen::Vector3d((c & 1) ? grid.dims.x() : 0, (c & 2) ? grid.dims.y() : 0, (c & 4) ? grid.dims.z() : 0) *
            grid.voxel_mm;
    q[c] = view.ToCamera(corner);
  }
  const Camera& cam = view.camera();
  double u0 = std::numeric_limits<double>::infinity(), v0 = u0, u1 = -u0, v1 = -u0;
  auto add = [&](const Eigen::Vector3d& p) {
    const double u = cam.fx * p.x() / p.z() + cam.cx, v = cam.fy * p.y() / p.z() + cam.cy;
    u0 = std::min(u0, u);
    u1 = std::max(u1, u);
    v0 = std::min(v0, v);
    v1 = std::max(v1, v);
  };
  for (int c = 0; c < 8; ++c) {
    if (q[c].z() >= kNear) add(q[c]);
    for (int axis = 0; axis < 3; ++axis) {  // the edge to the corner differing in this axis
      const int d = c ^ (1 << axis);
      if (d < c || (q[c].z() >= kNear) == (q[d].z() >= kNear)) continue;
      const double t = (kNear - q[c].z()) / (q[d].z() - q[c].z());
      add(q[c] + t * (q[d] - q[c]));
    }
  }
  if (!(u1 >= u0)) return false;  // wholly behind the camera
  const double pad_u = 0.1 * cam.width, pad_v = 0.1 * cam.height;
  return u1 >= -pad_u && v1 >= -pad_v && u0 <= cam.width + pad_u && v0 <= cam.height + pad_v;
}

}  // namespace

void ReconstructOptions::Declare(OptionSet& set) {
  set.Path("images", &images_dir, PathRole::kInputFolder, "folder of turntable images");
  set.Path("rig", &rig_path, PathRole::kInputFile, "rig.yml (camera + turntable)");
  views.Declare(set);
  set.Path("silhouettes", &silhouettes_dir, PathRole::kInputFolder,
           "folder of silhouette masks <stem>.png (default: computed from the images)");
  segmentation.Declare(set);
  set.Path("background", &background, PathRole::kInputFile,
           "background: photo of the empty booth (same size as the images)");
  set.Int("decode_reduction", &decode_reduction,
          "decode images at 1/R size: 1 (exact), 2, 4, 8, or 0 = the smallest size the voxel footprint allows "
          "(faster, not exact)")
      .Range(0, 8);
  set.Flag("allow_corrupt_images", &allow_corrupt_images,
           "use views whose JPEG data is corrupt, with a warning in report.json, instead of refusing them");
  sfs.Declare(set);
  view_check.Declare(set);
  set.Number("memory_gb", &memory_gb, "memory the stage may use, GiB (0: 3/4 of physical memory)")
      .Range(0, 1 << 20)
      .NoEffectOnOutput();
}

std::vector<fs::path> ReconstructOptions::InputPaths() const {
  ReconstructOptions copy = *this;
  return panicle3d::InputPaths(OptionSet::Declared(&copy));
}

void ReconstructOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (images_dir.empty()) ThrowOptionError("images", "give the folder of turntable images");
  if (rig_path.empty()) ThrowOptionError("rig", "give the rig.yml of the turntable (calibrate writes it)");
  views.Check();
  segmentation.Check();
  if (silhouettes_dir.empty() && segmentation.method == silhouette::SilhouetteMethod::kBackground &&
      background.empty()) {
    ThrowOptionError("background", "`method` background needs a photo of the empty booth");
  }
  if (decode_reduction != 0 && decode_reduction != 1 && decode_reduction != 2 && decode_reduction != 4 &&
      decode_reduction != 8) {
    ThrowOptionError("decode_reduction", "{} is invalid; give 0 (automatic), 1, 2, 4 or 8", decode_reduction);
  }
  sfs.Check();
  view_check.Check();
}

LoadedViews LoadViews(const ReconstructOptions& options, const Rig& rig, const std::vector<PosedView>& posed,
                      int reduction, const ProgressCallback& progress, CorruptImageLog* accept_corrupt) {
  const Camera camera = carving::ReduceCamera(rig.camera, reduction);
  // Full-resolution masks to write: decode at full size once, compute the mask there and
  // shrink image and mask, instead of a second, separate silhouette pass over the images.
  const bool write_masks = options.silhouettes_dir.empty() && !options.write_silhouettes_dir.empty();
  const int decode_reduction = write_masks ? 1 : reduction;
  if (write_masks) EnsureWritableDirectory(options.write_silhouettes_dir, "`out`");
  cv::Mat background;
  if (options.silhouettes_dir.empty() && options.segmentation.method == silhouette::SilhouetteMethod::kBackground) {
    background = ReadImage(options.background, decode_reduction);
    if (background.cols * decode_reduction / reduction != camera.width ||
        background.rows * decode_reduction / reduction != camera.height) {
      ThrowInputError("{}: the background photo does not have the rig's image size {}x{}", options.background.string(),
                      rig.camera.width, rig.camera.height);
    }
  }
  LoadedViews loaded;
  loaded.views.resize(posed.size());
  loaded.colours.resize(posed.size());
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(std::size_t(0), posed.size(), [&](std::size_t i) {
    const PosedView& view = posed[i];
    cv::Mat bgr = ReadImage(view.image_path, decode_reduction, accept_corrupt);
    cv::Mat mask;
    if (write_masks) {
      if (bgr.cols != rig.camera.width || bgr.rows != rig.camera.height) {
        ThrowInputError("{}: the image is {}x{} but the rig's camera is {}x{}; use the rig.yml of this camera",
                        view.image_path.string(), bgr.cols, bgr.rows, rig.camera.width, rig.camera.height);
      }
      mask = silhouette::ComputeSilhouette(bgr, options.segmentation, background, view.image_path.string());
      WriteMask(options.write_silhouettes_dir / (fs::path(view.file_name).stem().string() + ".png"), mask);
      if (reduction > 1) {
        cv::Mat small_bgr, small_mask;
        cv::resize(bgr, small_bgr, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_AREA);
        cv::resize(mask, small_mask, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_AREA);
        bgr = small_bgr;
        mask = small_mask >= 128;
      }
    }
    if (bgr.cols != camera.width || bgr.rows != camera.height) {
      ThrowInputError("{}: the image is {}x{} at reduction {} but the rig's camera is {}x{} ({}x{} reduced); use the "
                      "rig.yml of this camera",
                      view.image_path.string(), bgr.cols, bgr.rows, reduction, rig.camera.width, rig.camera.height,
                      camera.width, camera.height);
    }
    if (write_masks) {
      // computed above
    } else if (!options.silhouettes_dir.empty()) {
      const fs::path mask_path = options.silhouettes_dir / (fs::path(view.file_name).stem().string() + ".png");
      mask = ReadMask(mask_path, cv::Size(rig.camera.width, rig.camera.height));
      if (reduction > 1) {
        cv::Mat reduced;
        cv::resize(mask, reduced, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_AREA);
        mask = reduced >= 128;
      }
    } else {
      mask = silhouette::ComputeSilhouette(bgr, options.segmentation, background, view.image_path.string());
    }
    loaded.views[i] = carving::CarvingView(view.file_name, camera, rig.CameraFromPlant(view.theta_deg), mask);
    loaded.colours[i] = surface::SilhouetteColours(loaded.views[i], bgr);
    ReportProgress(progress, "decode", ++done, posed.size());
  });
  return loaded;
}

namespace {

// The decode reduction to use (the option, or the automatic choice), with a warning when a
// voxel spans too few pixels for every visible surface voxel to get one.
int ResolveDecodeReduction(const ReconstructOptions& options, const Rig& rig, const std::vector<PosedView>& posed,
                           std::vector<std::string>* warnings) {
  const VoxelGrid& grid = options.sfs.grid;
  const double max_depth = MaxGridDepth(rig, posed, grid);
  int reduction = options.decode_reduction;
  if (reduction == 0) {
    reduction = surface::ChooseDecodeReduction(std::max(rig.camera.fx, rig.camera.fy), grid.voxel_mm, max_depth);
  }
  const Camera reduced = carving::ReduceCamera(rig.camera, reduction);
  const double footprint = std::max(reduced.fx, reduced.fy) * grid.voxel_mm / max_depth;
  if (footprint < std::sqrt(2.0)) {
    // At full size a lower reduction is no remedy.
    const std::string remedy = reduction > 1 ? "use a lower `decode_reduction` or a coarser `voxel_mm`"
                                             : "use a coarser `voxel_mm`, a grid that ends nearer the cameras "
                                               "(`grid_dims`, `grid_origin`) or photos with more pixels";
    warnings->push_back(fmt::format(
        "a {} mm voxel spans only {:.2f} px at the far side of the grid (decode reduction {}); some visible surface "
        "voxels may get no pixel: {}",
        grid.voxel_mm, footprint, reduction, remedy));
  }
  return reduction;
}

// The carving options with max_voxels set from the memory budget: fixed structures first
// (before allocating anything big), then the carved model may use what is left (~24 bytes
// per surviving voxel while carving and colouring).
carving::SfsOptions BudgetCarving(const ReconstructOptions& options, const Camera& reduced, std::size_t views) {
  const VoxelGrid& grid = options.sfs.grid;
  const std::uint64_t budget =
      options.memory_gb > 0 ? std::uint64_t(options.memory_gb * double(1ull << 30)) : PhysicalMemoryBytes() / 4 * 3;
  const double pixels = double(reduced.width) * reduced.height;
  const double fixed = double(carving::BrickOccupancy::TableBytes(grid)) + double(views) * pixels * 1.3 +
                       pixels * 16.0 + 2.0 * pixels * 12.0;
  if (fixed > double(budget)) {
    ThrowOptionError("grid_dims",
                     "this grid and {} views need about {:.1f} GiB, more than the {:.1f} GiB available; use a coarser "
                     "`voxel_mm`, a smaller `grid_dims` or a higher `decode_reduction`",
                     views, GiB(fixed), GiB(double(budget)));
  }
  carving::SfsOptions sfs = options.sfs;
  if (sfs.max_voxels == 0) sfs.max_voxels = std::uint64_t((double(budget) - fixed) / 24.0);
  return sfs;
}

// Views without silhouette pixels carve everything they see: a warning each, an error
// when no view has one.
void CheckSilhouettesFound(const ReconstructOptions& options, const std::vector<carving::CarvingView>& views,
                           std::vector<std::string>* warnings) {
  std::size_t empty_views = 0;
  for (const carving::CarvingView& view : views) {
    if (view.foreground_pixels() != 0) continue;
    ++empty_views;
    warnings->push_back(fmt::format("{}: no silhouette pixel; this view carves everything it sees", view.name()));
  }
  if (empty_views == views.size()) {
    ThrowInputError("{}: no view has a silhouette pixel; check the images, `method`/`min_sum` or `silhouettes`",
                    options.images_dir.string());
  }
}

// A view that does not see the grid carves nothing (voxels outside an image survive it by
// default) or, with outside_image_carves, everything: with none seeing it, SFS would
// return the whole grid as the plant, or nothing.
void CheckGridSeen(const ReconstructOptions& options, const std::vector<carving::CarvingView>& views,
                   std::vector<std::string>* warnings) {
  std::size_t blind_views = 0;
  for (const carving::CarvingView& view : views) {
    if (SeesGrid(view, options.sfs.grid)) continue;
    ++blind_views;
    if (options.sfs.outside_image_carves) {
      ThrowInputError("{}: the grid is outside this view, which with `outside_image_carves` carves every voxel; check "
                      "the rig ({}) and `grid_origin`/`grid_dims`/`voxel_mm`",
                      view.name(), options.rig_path.string());
    }
    warnings->push_back(fmt::format("{}: the grid is outside this view, which therefore carves nothing; check "
                                    "the rig and the grid",
                                    view.name()));
  }
  if (blind_views == views.size()) {
    ThrowInputError("{}: no view sees the voxel grid; check the camera pose in {} and `grid_origin`/`grid_dims`/"
                    "`voxel_mm`",
                    options.images_dir.string(), options.rig_path.string());
  }
}

// The carved model fails or is suspicious when it is empty, the whole grid, or touches
// the grid's border.
void CheckCarvedModel(const ReconstructOptions& options, const carving::Occupancy& srm,
                      std::vector<std::string>* warnings) {
  const VoxelGrid& grid = options.sfs.grid;
  // Legitimate for a region of interest inside the plant, but more often a rig or grid
  // that does not frame the plant.
  if (srm.indices.size() == grid.VoxelCount()) {
    warnings->push_back(fmt::format("the silhouettes carve no voxel of the grid: either it lies inside the plant "
                                    "or the rig ({}) and the grid do not frame the plant; check "
                                    "`grid_origin`/`grid_dims`/`voxel_mm`",
                                    options.rig_path.string()));
  }
  if (srm.indices.empty()) {
    ThrowInputError("{}: the silhouettes carve away every voxel; check the masks (`min_sum`, `method`), the rig, "
                    "and that the grid (`grid_origin`/`grid_dims`/`voxel_mm`) contains the plant",
                    options.images_dir.string());
  }
  std::uint64_t border = 0;
  for (const std::uint64_t index : srm.indices) {
    const Eigen::Vector3i v = grid.Coordinates(index);
    if ((v.array() == 0).any() || (v.array() == grid.dims.array() - 1).any()) ++border;
  }
  if (border > 0) {
    warnings->push_back(fmt::format("{} SRM voxels touch the grid border: the plant may extend outside the grid; "
                                    "enlarge `grid_dims` or move `grid_origin`",
                                    border));
  }
}

}  // namespace

namespace {

// The views decoded (silhouettes included), timed as the stage `decode`; corrupt views
// that the options accept become warnings.
LoadedViews DecodeViews(const ReconstructOptions& options, const std::vector<PosedView>& posed,
                        const ProgressCallback& progress, ReconstructResult* result) {
  const auto start = Clock::now();
  CorruptImageLog corrupt;
  LoadedViews loaded = LoadViews(options, result->rig, posed, result->decode_reduction, progress,
                                 options.allow_corrupt_images ? &corrupt : nullptr);
  for (const std::string& line : corrupt.Lines()) result->warnings.push_back(line);
  result->stages.push_back({"decode", SecondsSince(start)});
  CheckSilhouettesFound(options, loaded.views, &result->warnings);
  CheckGridSeen(options, loaded.views, &result->warnings);
  return loaded;
}

// SFS, then each view's sole carving (stage `view_check`), then SSRM, then the views
// measured against both; the inconsistent ones are marked dropped when the options say so.
// The carved model is checked by the caller, once it is final.
void CarveAndColour(const ReconstructOptions& options, const carving::SfsOptions& sfs, const LoadedViews& loaded,
                    const surface::FirstHitCallback& on_view_hits, const ProgressCallback& progress,
                    ReconstructResult* result) {
  auto start = Clock::now();
  result->srm = carving::CarveHierarchical(loaded.views, sfs, progress);
  result->stages.push_back({"sfs", SecondsSince(start)});

  carving::SoleCarving alone;
  alone.carved_alone.assign(loaded.views.size(), 0);
  if (options.view_check.max_z > 0) {
    start = Clock::now();
    alone = carving::CountSoleCarving(loaded.views, sfs, progress);
    if (alone.survivors != result->srm.indices.size()) {
      ThrowInternalError("the view check kept {} voxels where carving kept {}", alone.survivors,
                         result->srm.indices.size());
    }
    result->stages.push_back({"view_check", SecondsSince(start)});
  }

  start = Clock::now();
  result->ssrm = surface::ColourSurface(loaded.views, loaded.colours, result->srm, on_view_hits, progress);
  result->stages.push_back({"ssrm", SecondsSince(start)});
  result->view_check =
      CheckViews(loaded.views, alone, result->ssrm, result->srm.indices.size(), options.view_check, &result->warnings);
  if (!options.view_check.drop_inconsistent) return;
  for (const std::size_t v : result->view_check.consistency.inconsistent) {
    result->view_check.dropped.push_back(loaded.views[v].name());
  }
}

// SFS and SSRM again without the dropped views, timed as the stage `recarve`; first hits
// go to on_view_hits under the views' capture-order indices.
void RecarveWithoutDropped(const ReconstructOptions& options, const carving::SfsOptions& sfs, LoadedViews* loaded,
                           const surface::FirstHitCallback& on_view_hits, const ProgressCallback& progress,
                           ReconstructResult* result) {
  const auto start = Clock::now();
  const std::vector<std::size_t>& dropped = result->view_check.consistency.inconsistent;
  LoadedViews kept;
  std::vector<int> original;
  for (std::size_t v = 0; v < loaded->views.size(); ++v) {
    if (std::binary_search(dropped.begin(), dropped.end(), v)) continue;
    kept.views.push_back(std::move(loaded->views[v]));
    kept.colours.push_back(std::move(loaded->colours[v]));
    original.push_back(int(v));
  }
  *loaded = LoadedViews();
  result->srm = carving::CarveHierarchical(kept.views, sfs, progress);
  surface::FirstHitCallback forward;
  if (on_view_hits) {
    forward = [&](int view, const std::vector<surface::FirstHit>& hits) {
      on_view_hits(original[std::size_t(view)], hits);
    };
  }
  result->ssrm = surface::ColourSurface(kept.views, kept.colours, result->srm, forward, progress);
  result->stages.push_back({"recarve", SecondsSince(start)});
  result->warnings.push_back(fmt::format("carved again without {} inconsistent view{}: {}", dropped.size(),
                                         dropped.size() == 1 ? "" : "s", fmt::join(result->view_check.dropped, ", ")));
}

}  // namespace

ReconstructResult Reconstruct(const ReconstructOptions& options, const ProgressCallback& progress,
                              const surface::FirstHitCallback& on_view_hits, const std::function<void()>& on_recolour) {
  options.Check();
  ReconstructResult result;
  result.rig = ReadRigYaml(options.rig_path);
  const std::vector<PosedView> posed = ResolveViews(options.images_dir, options.views, result.rig);
  for (const PosedView& v : posed) result.view_names.push_back(v.file_name);
  result.decode_reduction = ResolveDecodeReduction(options, result.rig, posed, &result.warnings);
  const carving::SfsOptions sfs =
      BudgetCarving(options, carving::ReduceCamera(result.rig.camera, result.decode_reduction), posed.size());

  LoadedViews loaded = DecodeViews(options, posed, progress, &result);
  CarveAndColour(options, sfs, loaded, on_view_hits, progress, &result);
  if (!result.view_check.dropped.empty()) {
    if (on_recolour) on_recolour();
    RecarveWithoutDropped(options, sfs, &loaded, on_view_hits, progress, &result);
  }
  CheckCarvedModel(options, result.srm, &result.warnings);  // the final model's
  return result;
}

void ReconstructCommandOptions::Declare(OptionSet& set) {
  reconstruct.Declare(set);
  set.Path("out", &out_dir, PathRole::kOutput, "output folder (created)").NoEffectOnOutput();
  set.Flag("overwrite", &overwrite, "replace an existing output folder").NoEffectOnOutput();
}

void ReconstructCommandOptions::Check() const {
  reconstruct.Check();
  CheckDeclaredRanges(*this);
  if (out_dir.empty()) ThrowOptionError("out", "give an output folder");
}

ReconstructResult ReconstructAndWrite(const ReconstructCommandOptions& options, const ProgressCallback& progress) {
  options.Check();
  ReconstructCommandOptions copy = options;
  const OptionSet set = OptionSet::Declared(&copy);
  // Before the work, not only when writing the result.
  StagingDirectory::CheckDestination(options.out_dir, options.overwrite, InputPaths(set));
  ReconstructResult result = Reconstruct(options.reconstruct, progress);
  StagingDirectory staging(options.out_dir, options.overwrite, InputPaths(set));
  const auto start = Clock::now();
  WritePly(staging.path() / "SRM.ply", VoxelCentresCloud(result.srm.grid, result.srm.indices));
  PointCloud ssrm = VoxelCentresCloud(result.ssrm.grid, result.ssrm.indices);
  ssrm.colors = result.ssrm.colours;
  WritePly(staging.path() / "SSRM.ply", ssrm);
  result.stages.push_back({"write", SecondsSince(start)});

  nlohmann::json report = CommandReport("reconstruct", set, &result.stages);
  report["stages"] = StagesJson(result.stages);
  report["peak_rss_bytes"] = PeakRssBytes();
  report["decode_reduction"] = result.decode_reduction;
  report["counts"] = {
      {"views", result.view_names.size()}, {"SRM", result.srm.indices.size()}, {"SSRM", result.ssrm.indices.size()}};
  report["view_consistency"] = ViewCheckJson(result.view_check);
  report["warnings"] = result.warnings;
  WriteBytesAtomically(staging.path() / "report.json", JsonText(report));
  staging.Commit();
  return result;
}

nlohmann::json CommandReport(const std::string& command, const OptionSet& set, std::vector<StageTime>* stages) {
  const auto start = Clock::now();
  nlohmann::json report = {{"version", PANICLE3D_VERSION},
                           {"command", command},
                           {"options", ResolvedOptions(set)},
                           {"inputs", ChecksumInputs(set)}};
  stages->push_back({"checksums", SecondsSince(start)});
  return report;
}

nlohmann::json StagesJson(const std::vector<StageTime>& stages) {
  nlohmann::json j = nlohmann::json::array();
  for (const StageTime& s : stages) j.push_back({{"name", s.name}, {"seconds", s.seconds}});
  return j;
}

}  // namespace panicle3d::pipeline
