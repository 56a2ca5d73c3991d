#pragma once
// 3D panicle segmentation accuracy (paper section 2.9): IoU = TP / (TP + FP + FN) over
// the SRM's voxels. The truth labels a voxel of the plant; SFS also keeps visual-hull
// excess that is not plant, so every SRM voxel outside the truth takes the label of its
// nearest truth voxel (Euclidean distance between voxel centres; ties
// as the exact k-d tree search resolves them, deterministically) - what a person labelling
// the SRM in CloudCompare would do.
#include <cstdint>
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "panicle3d/core/voxel_grid.h"

namespace panicle3d {
class OptionSet;
struct PointCloud;
}  // namespace panicle3d

namespace panicle3d::evaluation {

struct Metrics3d {
  std::uint64_t srm_voxels = 0, tp = 0, fp = 0, fn = 0, tn = 0;
  std::uint64_t labels_transferred = 0;  // SRM voxels labelled from their nearest truth voxel
  double iou = 0, precision = 0, recall = 0, f_measure = 0;
};

// Truth panicle flag for every SRM voxel (srm: ascending grid indices; truth_indices
// ascending with one label per entry, 1 = panicle). Voxels with no truth voxel within
// `max_search_voxels` voxel edges count as plant.
std::vector<std::uint8_t> TransferTruthLabels(const VoxelGrid& grid, const std::vector<std::uint64_t>& srm,
                                              const std::vector<std::uint64_t>& truth_indices,
                                              const std::vector<std::uint8_t>& truth_is_panicle,
                                              int max_search_voxels = 32, std::uint64_t* transferred = nullptr);

// Counts over SRM voxels; both vectors aligned with the SRM.
Metrics3d ComparePanicleLabels(const std::vector<std::uint8_t>& predicted, const std::vector<std::uint8_t>& truth);

// A truth voxels.ply (uchar label, and int panicle where the simulator wrote it) on
// `grid`: ascending indices, a voxel shared by several truth points is panicle if any is,
// and takes the lowest of their panicle ids. Throws InputError naming the file.
struct TruthVoxels {
  VoxelGrid grid;
  std::vector<std::uint64_t> indices;
  std::vector<std::uint8_t> is_panicle;
  std::vector<std::uint16_t> panicle;  // parallel to indices; empty when the file has no panicle ids
};
TruthVoxels ReadTruthVoxels(const std::filesystem::path& truth_ply, const VoxelGrid& grid);

// As TransferTruthLabels, the truth panicle id (0: not panicle) of every SRM voxel;
// `truth.panicle` must not be empty.
std::vector<std::uint16_t> TransferTruthPanicles(const VoxelGrid& grid, const std::vector<std::uint64_t>& srm,
                                                 const TruthVoxels& truth, int max_search_voxels = 32);

// Grid indices of a cloud of voxel centres (SRM.ply, PM.ply); throws InputError naming
// `source` for a point outside `grid` or off its centres.
std::vector<std::uint64_t> CloudVoxelIndices(const PointCloud& cloud, const VoxelGrid& grid,
                                             const std::filesystem::path& source);

// SRM.ply and PM.ply against truth read before (`run --truth` reads it before the run, so a
// bad truth file fails before the work rather than after).
Metrics3d EvaluatePanicleFiles(const std::filesystem::path& srm_ply, const std::filesystem::path& pm_ply,
                               const TruthVoxels& truth);

// `panicle3d evaluate 3d`: SRM.ply, PM.ply and truth voxels.ply (uchar label) are mapped
// onto `grid` (a truth voxel shared by several truth points is panicle if any is); PM
// must be a subset of the SRM.
Metrics3d EvaluatePanicleFiles(const std::filesystem::path& srm_ply, const std::filesystem::path& pm_ply,
                               const std::filesystem::path& truth_ply, const VoxelGrid& grid);

nlohmann::json ToJson(const Metrics3d& metrics);

// `panicle3d evaluate 3d`: EvaluatePanicleFiles on the options' files and grid.
struct Evaluate3dOptions {
  std::filesystem::path srm_ply;    // SRM.ply (required)
  std::filesystem::path pm_ply;     // the predicted panicle model, PM.ply (required)
  std::filesystem::path truth_ply;  // truth voxels.ply with uchar label (required)
  std::filesystem::path json_path;  // also write ToJson(metrics) here (empty: not)
  VoxelGrid grid;                   // the grid SRM and PM were made on

  void Declare(OptionSet& set);
  void Check() const;
};

// Throws InputError as EvaluatePanicleFiles does, and when json_path cannot be written
// (checked before the files are read).
Metrics3d Evaluate3d(const Evaluate3dOptions& options);

}  // namespace panicle3d::evaluation
