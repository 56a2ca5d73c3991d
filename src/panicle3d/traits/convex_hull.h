#pragma once
// Volume of the convex hull of a point set (PCL's ConvexHull, i.e. qhull), kept behind a
// plain interface so only convex_hull_pcl.cc sees PCL.
#include <vector>

#include <Eigen/Core>

namespace panicle3d::traits {

// mm^3 for points in mm; 0 for fewer than four points or points that span no volume
// (all on one plane or line), which qhull would reject.
double ConvexHullVolume(const std::vector<Eigen::Vector3f>& points);

}  // namespace panicle3d::traits
