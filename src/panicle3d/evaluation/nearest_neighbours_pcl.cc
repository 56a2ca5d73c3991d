#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <tbb/parallel_for.h>

#include "panicle3d/core/error.h"
#include "panicle3d/evaluation/nearest_neighbours.h"

namespace panicle3d::evaluation {

void NearestNeighbours(const std::vector<Eigen::Vector3f>& references, const std::vector<Eigen::Vector3f>& queries,
                       std::vector<std::uint32_t>* nearest, std::vector<float>* squared_distance) {
  if (references.empty()) ThrowInternalError("NearestNeighbours: no reference points");
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize(references.size());
  for (std::size_t i = 0; i < references.size(); ++i) {
    (*cloud)[i] = pcl::PointXYZ(references[i].x(), references[i].y(), references[i].z());
  }
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  nearest->assign(queries.size(), 0);
  squared_distance->assign(queries.size(), 0.0f);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, queries.size(), 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      std::vector<int> index(1);
                      std::vector<float> distance(1);
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const pcl::PointXYZ q(queries[i].x(), queries[i].y(), queries[i].z());
                        if (tree.nearestKSearch(q, 1, index, distance) != 1)
                          ThrowInternalError("k-d tree search found nothing");
                        (*nearest)[i] = std::uint32_t(index[0]);
                        (*squared_distance)[i] = distance[0];
                      }
                    });
}

}  // namespace panicle3d::evaluation
