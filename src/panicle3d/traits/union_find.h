#pragma once
// Disjoint sets over 0..n-1 with path halving: the clusters of contacts, level-set pieces
// and joined instances.
#include <cstdint>
#include <numeric>
#include <vector>

namespace panicle3d::traits {

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t Find(std::uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void Join(std::uint32_t a, std::uint32_t b) { parent[Find(a)] = Find(b); }
};

}  // namespace panicle3d::traits
