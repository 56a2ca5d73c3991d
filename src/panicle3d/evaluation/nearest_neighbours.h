#pragma once
// Exact nearest-neighbour queries (PCL's FLANN k-d tree), kept behind a plain interface
// so only nearest_neighbours_pcl.cc sees PCL.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace panicle3d::evaluation {

// For every query point, the index of the nearest reference point (Euclidean) and its
// squared distance. `references` must not be empty.
void NearestNeighbours(const std::vector<Eigen::Vector3f>& references, const std::vector<Eigen::Vector3f>& queries,
                       std::vector<std::uint32_t>* nearest, std::vector<float>* squared_distance);

}  // namespace panicle3d::evaluation
