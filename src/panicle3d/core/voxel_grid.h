#pragma once
// The regular voxel grid of docs/formats.md#voxel-grid, in the plant frame P. Default:
// the paper's 1024 x 1024 x 1000 voxels of 1 mm with origin (-512, -512, 0) mm.
#include <cmath>
#include <cstdint>
#include <string>

#include <Eigen/Core>

namespace panicle3d {

class OptionSet;

struct VoxelGrid {
  Eigen::Vector3d origin_mm{-512.0, -512.0, 0.0};  // corner of voxel (0,0,0)
  Eigen::Vector3i dims{1024, 1024, 1000};          // voxels along x, y, z
  double voxel_mm = 1.0;                           // edge length

  // Rejects non-positive or non-finite sizes and grids whose voxel count does not fit
  // a 64-bit index with room to spare (> 2^40 voxels). `source` names the option.
  void Check(const std::string& source = "`grid_dims`/`voxel_mm`") const;
  // grid_origin, grid_dims and voxel_mm; CheckDeclared() checks them as options.
  void Declare(OptionSet& set);
  void CheckDeclared() const;

  std::uint64_t VoxelCount() const {
    return std::uint64_t(dims.x()) * std::uint64_t(dims.y()) * std::uint64_t(dims.z());
  }
  Eigen::Vector3d Centre(int i, int j, int k) const {
    return origin_mm + (Eigen::Vector3d(i, j, k).array() + 0.5).matrix() * voxel_mm;
  }
  // Linear index with x fastest, then y, then z.
  std::uint64_t Index(int i, int j, int k) const { return (std::uint64_t(k) * dims.y() + j) * dims.x() + i; }
  Eigen::Vector3i Coordinates(std::uint64_t index) const {
    const std::uint64_t nx = dims.x(), ny = dims.y();
    return {int(index % nx), int((index / nx) % ny), int(index / (nx * ny))};
  }
  bool Contains(const Eigen::Vector3i& v) const { return (v.array() >= 0).all() && (v.array() < dims.array()).all(); }
  // Voxel containing a point (may be outside the grid; check with Contains).
  Eigen::Vector3i VoxelOf(const Eigen::Vector3d& point_mm) const {
    const Eigen::Vector3d f = (point_mm - origin_mm) / voxel_mm;
    return {int(std::floor(f.x())), int(std::floor(f.y())), int(std::floor(f.z()))};
  }
};

}  // namespace panicle3d
