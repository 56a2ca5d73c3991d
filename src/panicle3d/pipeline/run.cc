#include "panicle3d/pipeline/run.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <utility>

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>

#include "panicle3d/carving/reduced_camera.h"
#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/core/provenance.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/core/staging_directory.h"
#include "panicle3d/core/view_source.h"
#include "panicle3d/pipeline/peak_rss.h"
#include "panicle3d/report/plant_report.h"
#include "panicle3d/segmentation2d/segment.h"
#include "panicle3d/segmentation3d/voting.h"
#include "panicle3d/silhouette/silhouette.h"
#include "panicle3d/traits/panicle_table.h"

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
    if (!cloud.colors.empty())
      text += fmt::format(" {} {} {}", cloud.colors[i][0], cloud.colors[i][1], cloud.colors[i][2]);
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
        ThrowOptionError("panicle_view_list", "{} is not one of the {} views; use image file names", name,
                         posed.size());
      }
      chosen.push_back(i);
    }
    std::sort(chosen.begin(), chosen.end());
    chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
    return chosen;
  }
  const std::size_t n = options.panicle_views == 0 ? posed.size() : std::size_t(options.panicle_views);
  if (n > posed.size()) {
    ThrowOptionError("panicle_views", "{}: only {} views are available", options.panicle_views, posed.size());
  }
  return EvenlySpacedViews(posed.size(), n);
}

// The 2D panicle masks of the voting views by the model, written to OUT/masks/panicle and
// kept in memory by stem; none when ready-made masks were given.
std::map<std::string, cv::Mat> SegmentVotingViews(const RunOptions& options, const ReconstructOptions& reconstruct,
                                                  const std::vector<PosedView>& posed,
                                                  const std::vector<std::size_t>& voting, const fs::path& out_dir,
                                                  const ProgressCallback& progress) {
  std::map<std::string, cv::Mat> segmented;
  if (!options.panicle_masks_dir.empty()) return segmented;
  segmentation2d::SegmentOptions s;
  s.model_path = options.model_path;
  s.panicle_threshold = options.panicle_threshold;
  for (std::size_t i : voting) s.image_paths.push_back(posed[i].image_path);
  s.out_dir = out_dir;
  s.silhouettes_dir = reconstruct.silhouettes_dir;
  // The reconstruction computes the full-size silhouettes later; meanwhile the colour
  // rule at the decoded scale skips the booth's tiles.
  s.compute_silhouettes = false;
  s.allow_corrupt_images = reconstruct.allow_corrupt_images;
  if (s.silhouettes_dir.empty() && reconstruct.segmentation.method != silhouette::SilhouetteMethod::kBackground) {
    s.skip_by_colour = reconstruct.segmentation;
  }
  s.keep_masks = true;
  segmentation2d::SegmentResult segment = segmentation2d::Segment(s, progress);
  for (auto& [stem, mask] : segment.masks) segmented[stem] = std::move(mask);
  return segmented;
}

// Every voting view has a mask, kept or on disk, of the camera's size.
void CheckVotingMasks(const Rig& rig, const std::vector<PosedView>& posed, const std::vector<std::size_t>& voting,
                      const fs::path& masks_dir, const std::map<std::string, cv::Mat>& segmented) {
  const cv::Size camera_size(rig.camera.width, rig.camera.height);
  for (std::size_t i : voting) {
    const std::string stem = fs::path(posed[i].file_name).stem().string();
    const auto kept = segmented.find(stem);
    if (kept == segmented.end() && !fs::exists(masks_dir / (stem + ".png"))) {
      ThrowInputError("{}: no panicle mask for view {}; give one <stem>.png per voting view", masks_dir.string(),
                      posed[i].file_name);
    }
    if (kept != segmented.end() && kept->second.size() != camera_size) {
      ThrowInputError("{}: the view is {}x{} but the rig's camera is {}x{}; check the rig and the images",
                      posed[i].image_path.string(), kept->second.cols, kept->second.rows, camera_size.width,
                      camera_size.height);
    }
  }
}

// Each voting view's mask at the resolution the views are decoded at (empty for the
// other views), taking the kept masks (one copy of each at a time) or reading the files
// in parallel.
std::vector<cv::Mat> VotingMasksAtDecodeSize(const RunOptions& options, const Rig& rig,
                                             const std::vector<PosedView>& posed,
                                             const std::vector<std::size_t>& voting, const fs::path& masks_dir,
                                             std::map<std::string, cv::Mat>* segmented, int decode_reduction) {
  CheckVotingMasks(rig, posed, voting, masks_dir, *segmented);
  const Camera reduced = carving::ReduceCamera(rig.camera, decode_reduction);
  const cv::Size camera_size(rig.camera.width, rig.camera.height);
  // One stem per view (ResolveViews rejects a.jpg beside a.png), so each kept mask has one reader.
  std::vector<cv::Mat> voting_masks(posed.size());
  tbb::parallel_for(std::size_t(0), voting.size(), [&](std::size_t n) {
    const std::size_t i = voting[n];
    const std::string stem = fs::path(posed[i].file_name).stem().string();
    cv::Mat full;  // 0/255, at the camera's size
    if (auto it = segmented->find(stem); it != segmented->end()) {
      std::swap(full, it->second);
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
  segmented->clear();
  return voting_masks;
}

struct RunClouds {
  PointCloud srm, ssrm, pm, spm;
};

// SRM (with each voxel's votes), SSRM (coloured), PM and SPM (the SSRM's rows in PM), the
// last two with each voxel's panicle instance.
RunClouds BuildClouds(const ReconstructResult& model, const segmentation3d::VoxelVotes& tally,
                      const segmentation3d::PanicleSegmentation& panicles, const traits::PanicleInstances& instances) {
  const VoxelGrid& grid = model.srm.grid;
  RunClouds c;
  c.srm = VoxelCentresCloud(grid, model.srm.indices);
  c.srm.scalars.push_back({"score", PlyScalarType::kInt, std::vector<double>(tally.score.begin(), tally.score.end())});
  c.srm.scalars.push_back({"votes", PlyScalarType::kInt, std::vector<double>(tally.votes.begin(), tally.votes.end())});
  c.ssrm = VoxelCentresCloud(grid, model.ssrm.indices);
  c.ssrm.colors = model.ssrm.colours;
  c.pm = VoxelCentresCloud(grid, panicles.pm_indices);
  std::vector<double> pm_panicle;
  pm_panicle.reserve(panicles.pm_indices.size());
  for (std::size_t i = 0; i < instances.srm_panicle.size(); ++i) {
    if (panicles.srm_is_panicle[i]) pm_panicle.push_back(instances.srm_panicle[i]);
  }
  std::vector<double> spm_panicle;
  std::size_t p = 0;  // SPM rows and PM indices ascend together
  for (std::size_t row : panicles.spm_ssrm_rows) {
    c.spm.points.push_back(c.ssrm.points[row]);
    c.spm.colors.push_back(c.ssrm.colors[row]);
    while (panicles.pm_indices[p] < model.ssrm.indices[row]) ++p;
    spm_panicle.push_back(pm_panicle[p]);
  }
  c.pm.scalars.push_back({"panicle", PlyScalarType::kInt, std::move(pm_panicle)});
  c.spm.scalars.push_back({"panicle", PlyScalarType::kInt, std::move(spm_panicle)});
  return c;
}

void WriteClouds(const RunClouds& clouds, const fs::path& dir, bool write_xyz) {
  const std::vector<std::pair<std::string, const PointCloud*>> named{
      {"SRM", &clouds.srm}, {"SSRM", &clouds.ssrm}, {"PM", &clouds.pm}, {"SPM", &clouds.spm}};
  for (const auto& [name, cloud] : named) {
    WritePly(dir / (name + ".ply"), *cloud);
    if (write_xyz) WriteXyz(dir / (name + ".xyz"), *cloud);
  }
}

// The SRM's vertical extent (bottom face of its lowest voxel to top face of its highest)
// and the PM's volume.
void MeasurePlant(const carving::Occupancy& srm, const segmentation3d::PanicleSegmentation& panicles,
                  RunResult* result) {
  const VoxelGrid& grid = srm.grid;
  if (!srm.indices.empty()) {
    int z_min = std::numeric_limits<int>::max(), z_max = std::numeric_limits<int>::min();
    for (const std::uint64_t index : srm.indices) {
      const int z = grid.Coordinates(index).z();
      z_min = std::min(z_min, z);
      z_max = std::max(z_max, z);
    }
    result->height_mm = double(z_max - z_min + 1) * grid.voxel_mm;
  }
  result->panicle_volume_mm3 = double(panicles.pm_indices.size()) * std::pow(grid.voxel_mm, 3);
}

nlohmann::json RunReport(const OptionSet& set, RunResult* result, const segmentation3d::PanicleSegmentation& panicles,
                         int decode_reduction, const std::vector<std::string>& voting_names) {
  nlohmann::json report = CommandReport("run", set, &result->stages);
  const RunResult& r = *result;
  report["stages"] = StagesJson(r.stages);
  report["peak_rss_bytes"] = PeakRssBytes();
  report["counts"] = {{"views", r.views},
                      {"voting_views", r.voting_views},
                      {"SRM", r.srm},
                      {"SSRM", r.ssrm},
                      {"PM", r.pm},
                      {"SPM", r.spm},
                      {"mask_points", r.mask_points},
                      {"supervoxels", r.supervoxels},
                      {"coarse_supervoxels", panicles.coarse_supervoxels},
                      {"internal_supervoxels", panicles.internal_supervoxels}};
  report["counts"]["panicles"] = r.panicles.size();
  report["traits"] = {{"height_mm", r.height_mm}, {"panicle_volume_mm3", r.panicle_volume_mm3}};
  report["traits"].update(traits::SummaryJson(traits::SummarisePanicles(r.panicles)));
  report["decode_reduction"] = decode_reduction;
  report["voting_view_names"] = voting_names;
  report["warnings"] = r.warnings;
  return report;
}

// report.json and report.html, the page built from the clouds in memory (as written) and
// the panicles as panicles.csv holds them, so that `panicle3d report` rebuilds the same
// page; timed as the stage `report`, which report.json then records. The run's outputs
// are complete by now: a page that cannot be built is a warning, not a failed run.
void WriteReports(const fs::path& dir, const RunClouds& clouds, RunResult* result) {
  const auto t0 = Clock::now();
  std::string html;
  try {
    report::PlantReportData page;
    page.title = report::PlantTitle(result->report);
    page.report = result->report;
    page.srm = &clouds.srm;
    page.ssrm = &clouds.ssrm;
    page.pm = &clouds.pm;
    page.spm = &clouds.spm;
    page.panicles = traits::ReadPanicleTable(dir / "panicles.csv");
    page.views = report::RunStripViews(result->report, dir);
    report::ReportResult written;
    html = report::PlantReportHtml(page, {}, &written);
  } catch (const std::exception& e) {
    result->warnings.push_back(fmt::format(
        "report.html not written ({}); the clouds and tables are complete: try `panicle3d report OUT`", e.what()));
    result->report["warnings"] = result->warnings;
  }
  result->stages.push_back({"report", SecondsSince(t0)});
  result->report["stages"] = StagesJson(result->stages);
  result->report["peak_rss_bytes"] = PeakRssBytes();
  WriteBytesAtomically(dir / "report.json", JsonText(result->report));
  if (!html.empty()) WriteBytesAtomically(dir / "report.html", html);
}

}  // namespace

std::vector<std::size_t> EvenlySpacedViews(std::size_t views, std::size_t n) {
  std::vector<std::size_t> chosen;
  for (std::size_t k = 0; k < n; ++k) chosen.push_back(std::size_t(std::llround(double(k) * views / n)) % views);
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  return chosen;
}

void RunOptions::Declare(OptionSet& set) {
  reconstruct.Declare(set);
  set.Path("model", &model_path, PathRole::kInputFile, "SegNet model for the 2D panicle masks (models/segnet-lite.pt)");
  set.Path("panicle_masks", &panicle_masks_dir, PathRole::kInputFolder,
           "ready-made 2D panicle masks <stem>.png instead of the model");
  set.Number("panicle_threshold", &panicle_threshold,
             "with a model: panicle probability above which a pixel votes panicle (0.5: the arg-max)")
      .Min(0, true)
      .Max(1, true);
  set.Int("panicle_views", &panicle_views, "N evenly spaced views vote (0: all)").Min(0);
  set.TextList("panicle_view_list", &panicle_view_list, "voting views by image file name, comma-separated");
  segmentation.Declare(set);
  traits.Declare(set);
  set.Flag("xyz", &write_xyz, "also write SRM.xyz, SSRM.xyz, PM.xyz, SPM.xyz text lists");
  set.Path("out", &out_dir, PathRole::kOutput, "output folder (created)").NoEffectOnOutput();
  set.Flag("overwrite", &overwrite, "replace an existing output folder").NoEffectOnOutput();
}

void RunOptions::Check() const {
  reconstruct.Check();
  segmentation.Check();
  traits.Check();
  CheckDeclaredRanges(*this);
  // Before decode, SFS and SSRM rather than when the supervoxel stage is reached.
  segmentation.supervoxels.CheckForGrid(reconstruct.sfs.grid.voxel_mm);
  if (out_dir.empty()) ThrowOptionError("out", "give an output folder");
  if (model_path.empty() == panicle_masks_dir.empty()) {
    ThrowOptionError("model",
                     "give exactly one of `model` model.pt (SegNet) or `panicle_masks` DIR (ready-made masks)");
  }
  if (panicle_views != 0 && !panicle_view_list.empty()) {
    ThrowOptionError("panicle_views", "give `panicle_views` or `panicle_view_list`, not both");
  }
}

namespace {

// The reconstruction, each voting view's first hits voted through its mask; the votes
// start over when the reconstruction drops inconsistent views and colours again.
ReconstructResult ReconstructAndVote(const ReconstructOptions& reconstruct, const std::vector<cv::Mat>& voting_masks,
                                     const ProgressCallback& progress,
                                     std::unique_ptr<segmentation3d::VoteAccumulator>* votes) {
  *votes = std::make_unique<segmentation3d::VoteAccumulator>();
  return Reconstruct(
      reconstruct, progress,
      [&](int view, const std::vector<surface::FirstHit>& hits) {
        if (!voting_masks[std::size_t(view)].empty()) (*votes)->AddView(hits, voting_masks[std::size_t(view)]);
      },
      [&] { *votes = std::make_unique<segmentation3d::VoteAccumulator>(); });
}

}  // namespace

RunResult RunPipeline(const RunOptions& options, const ProgressCallback& progress) {
  options.Check();
  RunOptions declared = options;
  const OptionSet set = OptionSet::Declared(&declared);
  RunResult result;
  const Rig rig = ReadRigYaml(options.reconstruct.rig_path);
  const std::vector<PosedView> posed = ResolveViews(options.reconstruct.images_dir, options.reconstruct.views, rig);
  const std::vector<std::size_t> voting = VotingViews(options, posed);
  result.views = posed.size();
  result.voting_views = voting.size();
  std::vector<fs::path> inputs = InputPaths(set);
  inputs.insert(inputs.end(), options.other_inputs.begin(), options.other_inputs.end());
  StagingDirectory staging(options.out_dir, options.overwrite, inputs);
  ReconstructOptions reconstruct = options.reconstruct;
  // Silhouettes at full resolution are written as part of the output by the
  // reconstruction's own decode (one pass over the images), so the 2D segmentation must
  // not need them first: it gets the masks only when they were given.
  if (reconstruct.silhouettes_dir.empty()) reconstruct.write_silhouettes_dir = staging.path() / "masks" / "silhouette";
  // Votes are cast from the SSRM's first hits, with each voting view's mask brought to
  // the resolution the views are decoded at.
  if (reconstruct.decode_reduction == 0) {
    reconstruct.decode_reduction =
        surface::ChooseDecodeReduction(std::max(rig.camera.fx, rig.camera.fy), reconstruct.sfs.grid.voxel_mm,
                                       MaxGridDepth(rig, posed, reconstruct.sfs.grid));
  }

  auto t0 = Clock::now();
  const fs::path segmented_dir = staging.path() / "masks" / "panicle";
  std::map<std::string, cv::Mat> segmented =
      SegmentVotingViews(options, reconstruct, posed, voting, segmented_dir, progress);
  const fs::path masks_dir = options.panicle_masks_dir.empty() ? segmented_dir : options.panicle_masks_dir;
  result.stages.push_back({"segment2d", SecondsSince(t0)});

  t0 = Clock::now();
  const std::vector<cv::Mat> voting_masks =
      VotingMasksAtDecodeSize(options, rig, posed, voting, masks_dir, &segmented, reconstruct.decode_reduction);
  result.stages.push_back({"voting_masks", SecondsSince(t0)});
  std::unique_ptr<segmentation3d::VoteAccumulator> votes;
  const ReconstructResult model = ReconstructAndVote(reconstruct, voting_masks, progress, &votes);
  result.stages.insert(result.stages.end(), model.stages.begin(), model.stages.end());
  result.warnings.insert(result.warnings.end(), model.warnings.begin(), model.warnings.end());

  t0 = Clock::now();
  const segmentation3d::VoxelVotes tally = votes->Tally(model.srm.indices);
  const segmentation3d::PanicleSegmentation panicles =
      segmentation3d::SegmentPanicles(model.srm, model.ssrm, tally, options.segmentation, progress);
  result.stages.push_back({"segment3d", SecondsSince(t0)});
  if (panicles.pm_indices.empty()) {
    result.warnings.push_back("no panicle found: PM.ply and SPM.ply are empty (check the 2D masks or the model)");
  }

  t0 = Clock::now();
  const traits::PanicleInstances instances =
      traits::SeparatePanicles(model.srm, panicles.srm_is_panicle, options.traits.instances);
  result.panicles =
      traits::MeasurePanicles(model.srm, instances, {&model.ssrm.indices, &model.ssrm.colours}, options.traits);
  result.stages.push_back({"traits", SecondsSince(t0)});

  t0 = Clock::now();
  const RunClouds clouds = BuildClouds(model, tally, panicles, instances);
  WriteClouds(clouds, staging.path(), options.write_xyz);
  traits::WritePanicleTable(staging.path() / "panicles.csv", result.panicles);
  result.stages.push_back({"write", SecondsSince(t0)});
  result.srm = clouds.srm.points.size();
  result.ssrm = clouds.ssrm.points.size();
  result.pm = clouds.pm.points.size();
  result.spm = clouds.spm.points.size();
  result.mask_points = panicles.mask_points;
  result.supervoxels = panicles.supervoxels;
  MeasurePlant(model.srm, panicles, &result);
  std::vector<std::string> voting_names;
  for (std::size_t i : voting) voting_names.push_back(posed[i].file_name);
  result.report = RunReport(set, &result, panicles, model.decode_reduction, voting_names);
  result.report["view_consistency"] = ViewCheckJson(model.view_check);
  WriteReports(staging.path(), clouds, &result);
  staging.Commit();
  return result;
}

}  // namespace panicle3d::pipeline
