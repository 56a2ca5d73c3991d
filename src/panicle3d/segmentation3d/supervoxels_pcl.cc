// The only translation unit that includes PCL's supervoxel clustering (slow and
// memory-hungry to compile): everything else sees supervoxels.h.
#include <map>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include "panicle3d/core/error.h"
#include "panicle3d/segmentation3d/supervoxels.h"

namespace panicle3d::segmentation3d {

namespace internal {

std::vector<std::uint32_t> PclSupervoxelLabels(const carving::Occupancy& srm, double voxel_resolution,
                                               double seed_resolution_mm) {
  const VoxelGrid& grid = srm.grid;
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
  pcl::SupervoxelClustering<pcl::PointXYZRGBA> vccs(static_cast<float>(voxel_resolution),
                                                    static_cast<float>(seed_resolution_mm));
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
    ThrowInternalError("PCL supervoxels returned {} labelled points for {} SRM voxels", labelled ? labelled->size() : 0,
                       cloud->size());
  }

  std::vector<std::uint32_t> labels(srm.indices.size());
  for (std::size_t i = 0; i < labelled->size(); ++i) {
    const pcl::PointXYZL& p = (*labelled)[i];
    if (p.x != (*cloud)[i].x || p.y != (*cloud)[i].y || p.z != (*cloud)[i].z) {
      ThrowInternalError("PCL supervoxels reordered the SRM voxels (point {})", i);
    }
    labels[i] = p.label;  // PCL's 0 is "no supervoxel", as ours
  }
  return labels;
}

}  // namespace internal
}  // namespace panicle3d::segmentation3d
