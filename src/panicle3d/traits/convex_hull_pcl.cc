#include <pcl/point_types.h>
#include <pcl/surface/convex_hull.h>
#include <Eigen/Eigenvalues>

#include "panicle3d/traits/convex_hull.h"

namespace panicle3d::traits {
namespace {

// Whether the points span a volume: the smallest principal spread is a measurable share
// of the largest (voxel centres on one plane have none).
bool SpansVolume(const std::vector<Eigen::Vector3f>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : points) mean += p.cast<double>();
  mean /= double(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector3d d = p.cast<double>() - mean;
    scatter += d * d.transpose();
  }
  const Eigen::Vector3d spread = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues();
  return spread.maxCoeff() > 0 && spread.minCoeff() > 1e-9 * spread.maxCoeff();
}

}  // namespace

double ConvexHullVolume(const std::vector<Eigen::Vector3f>& points) {
  if (points.size() < 4 || !SpansVolume(points)) return 0.0;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(points.size());
  for (const Eigen::Vector3f& p : points) cloud->emplace_back(p.x(), p.y(), p.z());
  pcl::ConvexHull<pcl::PointXYZ> hull;
  hull.setInputCloud(cloud);
  hull.setDimension(3);
  // Not setComputeAreaVolume: with it qhull prints its statistics to stderr. The volume
  // is the sum of the cones from an inner point (the vertices' centroid) over the facets,
  // each convex facet split into a fan of triangles.
  hull.setComputeAreaVolume(false);
  pcl::PointCloud<pcl::PointXYZ> vertices;
  std::vector<pcl::Vertices> facets;
  hull.reconstruct(vertices, facets);
  if (facets.empty() || vertices.empty()) return 0.0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const pcl::PointXYZ& v : vertices) centre += v.getVector3fMap().cast<double>();
  centre /= double(vertices.size());
  double volume = 0;
  for (const pcl::Vertices& facet : facets) {
    const auto at = [&](std::size_t k) {
      return Eigen::Vector3d(vertices[facet.vertices[k]].getVector3fMap().cast<double>() - centre);
    };
    for (std::size_t k = 1; k + 1 < facet.vertices.size(); ++k)
      volume += std::abs(at(0).dot(at(k).cross(at(k + 1)))) / 6.0;
  }
  return volume;
}

}  // namespace panicle3d::traits
