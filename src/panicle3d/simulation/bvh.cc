#include "panicle3d/simulation/bvh.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace panicle3d::simulation {
namespace {

constexpr int kBins = 12;
constexpr std::uint32_t kMaxLeafSize = 4;

double SurfaceArea(const Bounds& b) {
  const Eigen::Vector3d e = (b.max - b.min).cwiseMax(0.0);
  return 2.0 * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x());
}

// Float rounding in the slab test is ~1e-4 mm at booth distances; this padding keeps the
// test conservative (a box is never missed by a ray that enters it).
constexpr double kBoxPaddingMm = 0.05;

struct FloatRay {
  float origin[3];
  float inverse_direction[3];
};

// Slab test; returns the entry distance or +inf when the box is missed.
inline float EnterBox(const std::array<float, 3>& min, const std::array<float, 3>& max, const FloatRay& ray,
                      float t_max) {
  float t0 = 0.0f, t1 = t_max;
  for (int k = 0; k < 3; ++k) {
    float near = (min[k] - ray.origin[k]) * ray.inverse_direction[k];
    float far = (max[k] - ray.origin[k]) * ray.inverse_direction[k];
    if (near > far) std::swap(near, far);
    t0 = near > t0 ? near : t0;
    t1 = far < t1 ? far : t1;
    if (t0 > t1) return INFINITY;
  }
  return t0;
}

}  // namespace

Bvh::Bvh(const std::vector<Primitive>& primitives) : primitives_(primitives) {
  std::vector<Bounds> bounds(primitives.size());
  std::vector<Eigen::Vector3d> centres(primitives.size());
  for (std::size_t i = 0; i < primitives.size(); ++i) {
    bounds[i] = PrimitiveBounds(primitives[i]);
    centres[i] = bounds[i].Centre();
    scene_bounds_.Extend(bounds[i]);
  }
  order_.resize(primitives.size());
  for (std::uint32_t i = 0; i < order_.size(); ++i) order_[i] = i;
  nodes_.reserve(2 * primitives.size() + 1);
  nodes_.emplace_back();
  if (!primitives.empty()) Build(0, 0, std::uint32_t(order_.size()), bounds, centres);
}

void Bvh::Build(std::uint32_t node_index, std::uint32_t begin, std::uint32_t end, const std::vector<Bounds>& bounds,
                const std::vector<Eigen::Vector3d>& centres) {
  Bounds node_bounds, centre_bounds;
  for (std::uint32_t i = begin; i < end; ++i) {
    node_bounds.Extend(bounds[order_[i]]);
    centre_bounds.Extend(centres[order_[i]]);
  }
  for (int k = 0; k < 3; ++k) {
    nodes_[node_index].min[k] = float(node_bounds.min[k] - kBoxPaddingMm);
    nodes_[node_index].max[k] = float(node_bounds.max[k] + kBoxPaddingMm);
  }
  const std::uint32_t count = end - begin;
  auto make_leaf = [&] {
    nodes_[node_index].first = begin;
    nodes_[node_index].count = count;
  };
  if (count <= kMaxLeafSize) return make_leaf();

  int axis = 0;
  const Eigen::Vector3d extent = centre_bounds.max - centre_bounds.min;
  extent.maxCoeff(&axis);
  if (extent[axis] <= 0) return make_leaf();

  // Binned surface-area heuristic along the widest centroid axis.
  std::array<Bounds, kBins> bin_bounds;
  std::array<std::uint32_t, kBins> bin_counts{};
  const double scale = kBins / extent[axis];
  auto bin_of = [&](std::uint32_t primitive) {
    return std::min(kBins - 1, int((centres[primitive][axis] - centre_bounds.min[axis]) * scale));
  };
  for (std::uint32_t i = begin; i < end; ++i) {
    const int bin = bin_of(order_[i]);
    bin_bounds[bin].Extend(bounds[order_[i]]);
    ++bin_counts[bin];
  }
  double best_cost = INFINITY;
  int best_split = -1;
  for (int split = 1; split < kBins; ++split) {
    Bounds left, right;
    std::uint32_t n_left = 0, n_right = 0;
    for (int b = 0; b < split; ++b) {
      if (bin_counts[b]) left.Extend(bin_bounds[b]);
      n_left += bin_counts[b];
    }
    for (int b = split; b < kBins; ++b) {
      if (bin_counts[b]) right.Extend(bin_bounds[b]);
      n_right += bin_counts[b];
    }
    if (n_left == 0 || n_right == 0) continue;
    const double cost = n_left * SurfaceArea(left) + n_right * SurfaceArea(right);
    if (cost < best_cost) {
      best_cost = cost;
      best_split = split;
    }
  }
  if (best_split < 0) return make_leaf();
  const auto middle = std::partition(order_.begin() + begin, order_.begin() + end,
                                     [&](std::uint32_t primitive) { return bin_of(primitive) < best_split; });
  const std::uint32_t mid = std::uint32_t(middle - order_.begin());

  const std::uint32_t left_index = std::uint32_t(nodes_.size());
  nodes_.emplace_back();
  nodes_.emplace_back();
  nodes_[node_index].first = left_index;
  nodes_[node_index].count = 0;
  Build(left_index, begin, mid, bounds, centres);
  Build(left_index + 1, mid, end, bounds, centres);
}

bool Bvh::ClosestHit(const Ray& ray, double t_max, Hit* hit, std::uint32_t* primitive_index) const {
  if (order_.empty()) return false;
  FloatRay float_ray;
  for (int k = 0; k < 3; ++k) {
    float_ray.origin[k] = float(ray.origin[k]);
    // A zero component gives +-inf, which the slab test handles (no 0 * inf: boxes are
    // padded, so min - origin is never exactly zero in practice, and NaN compares false).
    float_ray.inverse_direction[k] = 1.0f / float(ray.direction[k]);
  }
  double closest = t_max;
  bool found = false;
  std::array<std::uint32_t, 128> stack;
  int top = 0;
  if (EnterBox(nodes_[0].min, nodes_[0].max, float_ray, float(closest)) == INFINITY) return false;
  stack[top++] = 0;
  Hit candidate;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        if (IntersectPrimitive(primitives_[order_[i]], ray, 0.0, closest, &candidate)) {
          closest = candidate.t;
          *hit = candidate;
          *primitive_index = order_[i];
          found = true;
        }
      }
      continue;
    }
    const Node& left = nodes_[node.first];
    const Node& right = nodes_[node.first + 1];
    const float limit = float(closest) + float(kBoxPaddingMm);
    const float t_left = EnterBox(left.min, left.max, float_ray, limit);
    const float t_right = EnterBox(right.min, right.max, float_ray, limit);
    // Push the farther child first so the nearer one is visited first.
    if (t_left <= t_right) {
      if (t_right != INFINITY) stack[top++] = node.first + 1;
      if (t_left != INFINITY) stack[top++] = node.first;
    } else {
      if (t_left != INFINITY) stack[top++] = node.first;
      if (t_right != INFINITY) stack[top++] = node.first + 1;
    }
  }
  return found;
}

}  // namespace panicle3d::simulation
