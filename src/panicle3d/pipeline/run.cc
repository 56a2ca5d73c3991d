#include "panicle3d/pipeline/run.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <utility>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "panicle3d/carving/reduced_camera.h"
#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/core/staging_directory.h"
#include "panicle3d/core/view_source.h"
#include "panicle3d/pipeline/peak_rss.h"
#include "panicle3d/segmentation2d/segment.h"
#include "panicle3d/segmentation3d/voting.h"
#include "panicle3d/silhouette/silhouette.h"

namespace panicle3d::pipeline {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }


void WriteXyz(const fs::path& path, const PointCloud& cloud) {
  std::string text;
  text.reserve(cloud.points.size() * 24);
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    text += fmt::format("{:.1f} {:.1f} {:.1f}", p.x(), p.y(), p.z());
    if (!cloud.colors.empty()) text += fmt::format(" {} {} {}", cloud.colors[i][0], cloud.colors[i][1], cloud.colors[i][2]);
    text += '\n';
  }
  WriteBytesAtomically(path, text);
}


std::vector<std::size_t> VotingViews(const RunOptions& options, const std::vector<PosedView>& posed) {
  if (!options.panicle_view_list.empty()) {
    std::vector<std::size_t> chosen;
    for (const std::string& name : options.panicle_view_list) {
      std::size_t i = 0;
      while (i < posed.size() && posed[i].file_name != name) ++i;
      if (i == posed.size()) {
        ThrowInputError("--panicle-view-list: {} is not one of the {} views; use image file names", name, posed.size());
      }
      chosen.push_back(i);
    }
    std::sort(chosen.begin(), chosen.end());
    chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
    return chosen;
  }
  const std::size_t n = options.panicle_views == 0 ? posed.size() : std::size_t(options.panicle_views);
  if (n > posed.size()) {
    ThrowInputError("--panicle-views {}: only {} views are available", options.panicle_views, posed.size());
  }
  return EvenlySpacedViews(posed.size(), n);
}

}  // namespace

std::vector<std::size_t> EvenlySpacedViews(std::size_t views, std::size_t n) {
  std::vector<std::size_t> chosen;
  for (std::size_t k = 0; k < n; ++k) chosen.push_back(std::size_t(std::llround(double(k) * views / n)) % views);
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  return chosen;
}

void RunOptions::Check() const {
  reconstruct.Check();
  segmentation.Check();
  // Before decode, SFS and SSRM rather than when the supervoxel stage is reached.
  segmentation.supervoxels.CheckForGrid(reconstruct.sfs.grid.voxel_mm);
  segmentation2d::CheckPanicleThreshold(panicle_threshold);
  if (out_dir.empty()) ThrowInputError("--out: give an output folder");
  if (model_path.empty() == panicle_masks_dir.empty()) {
    ThrowInputError("give exactly one of --model model.pt (SegNet) or --panicle-masks DIR (ready-made masks)");
  }
  if (panicle_views < 0) ThrowInputError("--panicle-views {}: use at least 1 (0 = all views)", panicle_views);
  if (panicle_views != 0 && !panicle_view_list.empty()) {
    ThrowInputError("give --panicle-views or --panicle-view-list, not both");
  }
}

RunResult RunPipeline(const RunOptions& options, const std::string& command, const nlohmann::json& parameters,
                      const ProgressCallback& progress) {
  options.Check();
  RunResult result;
  const Rig rig = ReadRigYaml(options.reconstruct.rig_path);
  const std::vector<PosedView> posed = ResolveViews(options.reconstruct.images_dir, options.reconstruct.views, rig);
  const std::vector<std::size_t> voting = VotingViews(options, posed);
  result.views = posed.size();
  result.voting_views = voting.size();
  std::vector<fs::path> inputs = options.reconstruct.InputPaths();
  inputs.push_back(options.model_path);
  inputs.push_back(options.panicle_masks_dir);
  inputs.insert(inputs.end(), options.other_inputs.begin(), options.other_inputs.end());
  StagingDirectory staging(options.out_dir, options.overwrite, inputs);
  ReconstructOptions reconstruct = options.reconstruct;

  // Silhouettes at full resolution are written as part of the output by the
  // reconstruction's own decode (one pass over the images), so `segment` below must
  // not need them first: it gets the masks only when they were given.
  if (reconstruct.silhouettes_dir.empty()) reconstruct.write_silhouettes_dir = staging.path() / "masks" / "silhouette";

  // 2D panicle masks of the voting views only.
  auto t0 = Clock::now();
  fs::path masks_dir = options.panicle_masks_dir;
  std::map<std::string, cv::Mat> segmented;  // stem -> mask just written by the segmentation
  if (masks_dir.empty()) {
    segmentation2d::SegmentOptions s;
    s.model_path = options.model_path;
    s.panicle_threshold = options.panicle_threshold;
    for (std::size_t i : voting) s.image_paths.push_back(posed[i].image_path);
    s.out_dir = staging.path() / "masks" / "panicle";
    s.silhouettes_dir = reconstruct.silhouettes_dir;
    if (s.silhouettes_dir.empty() && reconstruct.segmentation.method != silhouette::SilhouetteMethod::kBackground) {
      s.skip_by_colour = reconstruct.segmentation;
    }
    s.keep_masks = true;
    segmentation2d::SegmentResult segment = segmentation2d::Segment(s, progress);
    for (auto& [stem, mask] : segment.masks) segmented[stem] = std::move(mask);
    masks_dir = s.out_dir;
  }
  result.stages.push_back({"segment2d", SecondsSince(t0)});

  // Votes are cast from the SSRM's first hits, with each voting view's mask brought to
  // the resolution the views are decoded at.
  if (reconstruct.decode_reduction == 0) {
    reconstruct.decode_reduction = surface::ChooseDecodeReduction(
        std::max(rig.camera.fx, rig.camera.fy), reconstruct.sfs.grid.voxel_mm,
        MaxGridDepth(rig, posed, reconstruct.sfs.grid));
  }
  t0 = Clock::now();
  const Camera reduced = carving::ReduceCamera(rig.camera, reconstruct.decode_reduction);
  std::vector<cv::Mat> voting_masks(posed.size());
  const cv::Size camera_size(rig.camera.width, rig.camera.height);
  // One stem per view (ResolveViews rejects a.jpg beside a.png), so each kept mask has one reader.
  std::vector<std::string> stems(posed.size());
  for (std::size_t i : voting) {
    const std::string& stem = stems[i] = fs::path(posed[i].file_name).stem().string();
    const fs::path mask_path = masks_dir / (stem + ".png");
    const auto kept = segmented.find(stem);
    if (kept == segmented.end() && !fs::exists(mask_path)) {
      ThrowInputError("{}: no panicle mask for view {}; give one <stem>.png per voting view", masks_dir.string(),
                      posed[i].file_name);
    }
    if (kept != segmented.end() && kept->second.size() != camera_size) {
      ThrowInputError("{}: the view is {}x{} but the rig's camera is {}x{}; check the rig and the images",
                      posed[i].image_path.string(), kept->second.cols, kept->second.rows, camera_size.width,
                      camera_size.height);
    }
  }
  // Masks given as files are decoded in parallel (a 6000x4000 PNG takes ~0.15 s).
  tbb::parallel_for(std::size_t(0), voting.size(), [&](std::size_t n) {
    const std::size_t i = voting[n];
    const std::string& stem = stems[i];
    cv::Mat full;  // 0/255, at the camera's size
    if (auto it = segmented.find(stem); it != segmented.end()) {
      std::swap(full, it->second);  // one copy of each mask at a time (2.2 GB for 90 x 24 MP)
    } else {
      const fs::path mask_path = masks_dir / (stem + ".png");
      full = ReadMask(mask_path);
      // The masks are read before the images are decoded: name the rig, not "the image".
      if (full.size() != camera_size) {
        ThrowInputError("{}: mask is {}x{} but the camera in {} is {}x{}; check the rig and the masks",
                        mask_path.string(), full.cols, full.rows, options.reconstruct.rig_path.string(),
                        camera_size.width, camera_size.height);
      }
    }
    if (full.cols == reduced.width && full.rows == reduced.height) {
      voting_masks[i] = full;
      return;
    }
    cv::Mat small;
    cv::resize(full, small, cv::Size(reduced.width, reduced.height), 0, 0, cv::INTER_AREA);
    voting_masks[i] = small >= 128;
  });
  segmented.clear();
  result.stages.push_back({"voting_masks", SecondsSince(t0)});
  segmentation3d::VoteAccumulator votes;
  const ReconstructResult model = Reconstruct(reconstruct, progress, [&](int view, const std::vector<surface::FirstHit>& hits) {
    if (!voting_masks[std::size_t(view)].empty()) votes.AddView(hits, voting_masks[std::size_t(view)]);
  });
  result.stages.insert(result.stages.end(), model.stages.begin(), model.stages.end());
  result.warnings.insert(result.warnings.end(), model.warnings.begin(), model.warnings.end());

  t0 = Clock::now();
  const segmentation3d::VoxelVotes tally = votes.Tally(model.srm.indices);
  const segmentation3d::PanicleSegmentation panicles =
      segmentation3d::SegmentPanicles(model.srm, model.ssrm, tally, options.segmentation, progress);
  result.stages.push_back({"segment3d", SecondsSince(t0)});
  if (panicles.pm_indices.empty()) {
    result.warnings.push_back("no panicle found: PM.ply and SPM.ply are empty (check the 2D masks or the model)");
  }

  t0 = Clock::now();
  const VoxelGrid& grid = model.srm.grid;
  PointCloud srm = VoxelCentresCloud(grid, model.srm.indices);
  srm.scalars.push_back({"score", PlyScalarType::kInt, std::vector<double>(tally.score.begin(), tally.score.end())});
  srm.scalars.push_back({"votes", PlyScalarType::kInt, std::vector<double>(tally.votes.begin(), tally.votes.end())});
  PointCloud ssrm = VoxelCentresCloud(grid, model.ssrm.indices);
  ssrm.colors = model.ssrm.colours;
  const PointCloud pm = VoxelCentresCloud(grid, panicles.pm_indices);
  PointCloud spm;
  for (std::size_t row : panicles.spm_ssrm_rows) {
    spm.points.push_back(ssrm.points[row]);
    spm.colors.push_back(ssrm.colors[row]);
  }
  const std::vector<std::pair<std::string, const PointCloud*>> clouds{
      {"SRM", &srm}, {"SSRM", &ssrm}, {"PM", &pm}, {"SPM", &spm}};
  for (const auto& [name, cloud] : clouds) {
    WritePly(staging.path() / (name + ".ply"), *cloud);
    if (options.write_xyz) WriteXyz(staging.path() / (name + ".xyz"), *cloud);
  }
  result.stages.push_back({"write", SecondsSince(t0)});

  result.srm = srm.points.size();
  result.ssrm = ssrm.points.size();
  result.pm = pm.points.size();
  result.spm = spm.points.size();
  result.mask_points = panicles.mask_points;
  if (!model.srm.indices.empty()) {
    int z_min = std::numeric_limits<int>::max(), z_max = std::numeric_limits<int>::min();
    for (const std::uint64_t index : model.srm.indices) {
      const int z = grid.Coordinates(index).z();
      z_min = std::min(z_min, z);
      z_max = std::max(z_max, z);
    }
    result.height_mm = double(z_max - z_min + 1) * grid.voxel_mm;
  }
  result.panicle_volume_mm3 = double(panicles.pm_indices.size()) * std::pow(grid.voxel_mm, 3);
  result.supervoxels = panicles.supervoxels;
  nlohmann::json stages = nlohmann::json::array();
  for (const StageTime& s : result.stages) stages.push_back({{"name", s.name}, {"seconds", s.seconds}});
  std::vector<std::string> voting_names;
  for (std::size_t i : voting) voting_names.push_back(posed[i].file_name);
  result.report = {{"version", PANICLE3D_VERSION},
                   {"command", command},
                   {"parameters", parameters},
                   {"stages", stages},
                   {"peak_rss_bytes", PeakRssBytes()},
                   {"counts",
                    {{"views", result.views}, {"voting_views", result.voting_views}, {"SRM", result.srm},
                     {"SSRM", result.ssrm}, {"PM", result.pm}, {"SPM", result.spm},
                     {"mask_points", result.mask_points}, {"supervoxels", result.supervoxels},
                     {"coarse_supervoxels", panicles.coarse_supervoxels},
                     {"internal_supervoxels", panicles.internal_supervoxels}}},
                   {"traits", {{"height_mm", result.height_mm}, {"panicle_volume_mm3", result.panicle_volume_mm3}}},
                   {"decode_reduction", model.decode_reduction},
                   {"voting_view_names", voting_names},
                   {"warnings", result.warnings}};
  WriteBytesAtomically(staging.path() / "report.json", JsonText(result.report));
  staging.Commit();
  return result;
}

}  // namespace panicle3d::pipeline
