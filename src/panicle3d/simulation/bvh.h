#pragma once
// Bounding-volume hierarchy over the scene's primitives (binned SAH build, nearest-first
// traversal), so a ray costs O(log n) box tests instead of one test per primitive.
#include <array>
#include <cstdint>
#include <vector>

#include "panicle3d/simulation/primitives.h"

namespace panicle3d::simulation {

class Bvh {
 public:
  // Keeps a reference to `primitives`, which must outlive the Bvh and not change.
  explicit Bvh(const std::vector<Primitive>& primitives);

  // Nearest primitive entered by the ray with t in (0, t_max).
  bool ClosestHit(const Ray& ray, double t_max, Hit* hit, std::uint32_t* primitive_index) const;
  const Bounds& SceneBounds() const { return scene_bounds_; }

 private:
  // Boxes are stored in float, padded outward so the float slab test stays conservative;
  // 32-byte nodes keep traversal in cache.
  struct Node {
    std::array<float, 3> min, max;
    std::uint32_t first = 0;  // leaf: first index into order_; inner: index of left child
    std::uint32_t count = 0;  // primitives in a leaf; 0 for inner nodes (right child = first + 1)
  };
  void Build(std::uint32_t node_index, std::uint32_t begin, std::uint32_t end, const std::vector<Bounds>& bounds,
             const std::vector<Eigen::Vector3d>& centres);

  const std::vector<Primitive>& primitives_;
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> order_;
  Bounds scene_bounds_;
};

}  // namespace panicle3d::simulation
