// The only translation unit that includes PCL's supervoxel clustering (7 s, 650 MB to
// compile): everything else sees supervoxels.h.
#include <algorithm>
#include <map>
#include <unordered_map>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include "panicle3d/core/error.h"
#include "panicle3d/segmentation3d/supervoxels.h"

namespace panicle3d::segmentation3d {

void SupervoxelOptions::Check() const {
  if (!(voxel_resolution_mm >= 0) || voxel_resolution_mm > 100) {
    ThrowInputError("--vccs-voxel-mm {}: use 0 (the grid's voxel size) or a positive size in mm", voxel_resolution_mm);
  }
  if (!(seed_resolution_mm > 0) || seed_resolution_mm > 1000) {
    ThrowInputError("--seed-mm {}: the supervoxel seed spacing must be a positive size in mm", seed_resolution_mm);
  }
}

Supervoxels ComputeSupervoxels(const carving::Occupancy& srm, const SupervoxelOptions& options,
                               const ProgressCallback& progress) {
  options.Check();
  if (srm.indices.empty()) ThrowInputError("the shoot model (SRM) has no voxels: nothing to segment");
  const VoxelGrid& grid = srm.grid;
  const double voxel_resolution = options.voxel_resolution_mm > 0 ? options.voxel_resolution_mm : grid.voxel_mm;
  if (options.seed_resolution_mm < voxel_resolution) {
    ThrowInputError("--seed-mm {}: must be at least the voxel resolution ({} mm)", options.seed_resolution_mm,
                    voxel_resolution);
  }
  ReportProgress(progress, "supervoxels", 0, 1);

  pcl::PointCloud<pcl::PointXYZRGBA>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZRGBA>);
  cloud->resize(srm.indices.size());
  for (std::size_t i = 0; i < srm.indices.size(); ++i) {
    const Eigen::Vector3i v = grid.Coordinates(srm.indices[i]);
    const Eigen::Vector3d c = grid.Centre(v.x(), v.y(), v.z());
    pcl::PointXYZRGBA& p = (*cloud)[i];
    p.x = float(c.x());
    p.y = float(c.y());
    p.z = float(c.z());
    p.rgba = 0;
  }
  pcl::SupervoxelClustering<pcl::PointXYZRGBA> vccs(float(voxel_resolution), float(options.seed_resolution_mm));
  // The default transform is for single-view depth images (it warps z); ours is a volume.
  vccs.setUseSingleCameraTransform(false);
  vccs.setInputCloud(cloud);
  vccs.setColorImportance(0.0f);
  vccs.setSpatialImportance(1.0f);
  vccs.setNormalImportance(0.0f);
  std::map<std::uint32_t, pcl::Supervoxel<pcl::PointXYZRGBA>::Ptr> clusters;
  vccs.extract(clusters);
  const pcl::PointCloud<pcl::PointXYZL>::Ptr labelled = vccs.getLabeledCloud();
  // PCL has had reports of clouds coming back with extra or reordered points; check.
  if (!labelled || labelled->size() != cloud->size()) {
    ThrowInternalError("PCL supervoxels returned {} labelled points for {} SRM voxels",
                       labelled ? labelled->size() : 0, cloud->size());
  }

  Supervoxels result;
  result.label.assign(srm.indices.size(), 0);
  std::map<std::uint32_t, std::uint32_t> dense;  // PCL label -> 0-based id, ascending
  for (std::size_t i = 0; i < labelled->size(); ++i) {
    const pcl::PointXYZL& p = (*labelled)[i];
    if (p.x != (*cloud)[i].x || p.y != (*cloud)[i].y || p.z != (*cloud)[i].z) {
      ThrowInternalError("PCL supervoxels reordered the SRM voxels (point {})", i);
    }
    if (p.label != 0) dense.emplace(p.label, 0);
  }
  std::uint32_t next = 0;
  for (auto& entry : dense) entry.second = next++;

  // Voxels no seed reached: join a labelled 26-neighbour, or stand alone.
  std::unordered_map<std::uint64_t, std::size_t> position;
  position.reserve(srm.indices.size());
  for (std::size_t i = 0; i < srm.indices.size(); ++i) position.emplace(srm.indices[i], i);
  const std::uint32_t kUnset = ~std::uint32_t(0);
  for (std::size_t i = 0; i < labelled->size(); ++i) {
    const std::uint32_t pcl_label = (*labelled)[i].label;
    result.label[i] = pcl_label != 0 ? dense.at(pcl_label) : kUnset;
  }
  for (std::size_t i = 0; i < result.label.size(); ++i) {
    if (result.label[i] != kUnset) continue;
    const Eigen::Vector3i v = grid.Coordinates(srm.indices[i]);
    for (int d = 0; d < 27 && result.label[i] == kUnset; ++d) {
      const Eigen::Vector3i n = v + Eigen::Vector3i(d % 3 - 1, (d / 3) % 3 - 1, d / 9 - 1);
      if (d == 13 || !grid.Contains(n)) continue;
      const auto it = position.find(grid.Index(n.x(), n.y(), n.z()));
      if (it != position.end() && result.label[it->second] != kUnset) result.label[i] = result.label[it->second];
    }
    if (result.label[i] == kUnset) result.label[i] = next++;
  }

  // Centroids from our own voxel centres (not PCL's float ones), in a fixed order.
  result.centroids.assign(next, Eigen::Vector3d::Zero());
  std::vector<std::uint32_t> counts(next, 0);
  for (std::size_t i = 0; i < srm.indices.size(); ++i) {
    const Eigen::Vector3i v = grid.Coordinates(srm.indices[i]);
    result.centroids[result.label[i]] += grid.Centre(v.x(), v.y(), v.z());
    ++counts[result.label[i]];
  }
  for (std::uint32_t s = 0; s < next; ++s) result.centroids[s] /= double(counts[s]);

  // Adjacency from the voxels themselves: two supervoxels touch iff a voxel of one is a
  // 26-neighbour of a voxel of the other. PCL's getSupervoxelAdjacency() was measured to
  // give the interior supervoxels of a solid block no neighbours at all (its octree
  // adjacency is built for surface scans), which would disable the internal rule.
  for (std::size_t i = 0; i < srm.indices.size(); ++i) {
    const Eigen::Vector3i v = grid.Coordinates(srm.indices[i]);
    for (int d = 14; d < 27; ++d) {  // the 13 "forward" offsets: each pair is seen once
      const Eigen::Vector3i n = v + Eigen::Vector3i(d % 3 - 1, (d / 3) % 3 - 1, d / 9 - 1);
      if (!grid.Contains(n)) continue;
      const auto it = position.find(grid.Index(n.x(), n.y(), n.z()));
      if (it == position.end()) continue;
      const std::uint32_t a = result.label[i], b = result.label[it->second];
      if (a != b) result.edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(result.edges.begin(), result.edges.end());
  result.edges.erase(std::unique(result.edges.begin(), result.edges.end()), result.edges.end());
  ReportProgress(progress, "supervoxels", 1, 1);
  return result;
}

}  // namespace panicle3d::segmentation3d
