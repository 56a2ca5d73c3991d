#pragma once
// Position of a voxel in a sorted sparse voxel list (Occupancy::indices), by grid index:
// an open-addressing hash table sized to a power of two >= 2x the voxels, so the
// 26-neighbour lookups of supervoxel clustering cost one or two cache misses each,
// against a node allocation per voxel for std::unordered_map.
#include <cstdint>
#include <vector>

namespace panicle3d::segmentation3d {

class VoxelLookup {
 public:
  static constexpr std::uint32_t kAbsent = ~std::uint32_t(0);

  explicit VoxelLookup(const std::vector<std::uint64_t>& indices) {
    std::size_t size = 16;
    while (size < 2 * indices.size()) size *= 2;
    mask_ = size - 1;
    keys_.assign(size, kEmpty);
    values_.assign(size, kAbsent);
    for (std::size_t i = 0; i < indices.size(); ++i) {
      std::size_t slot = Hash(indices[i]) & mask_;
      while (keys_[slot] != kEmpty) slot = (slot + 1) & mask_;
      keys_[slot] = indices[i];
      values_[slot] = std::uint32_t(i);
    }
  }

  std::uint32_t Find(std::uint64_t index) const {
    for (std::size_t slot = Hash(index) & mask_;; slot = (slot + 1) & mask_) {
      if (keys_[slot] == index) return values_[slot];
      if (keys_[slot] == kEmpty) return kAbsent;
    }
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
  static std::size_t Hash(std::uint64_t x) {  // splitmix64 finaliser
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    x ^= x >> 31;
    return std::size_t(x);
  }
  std::size_t mask_ = 0;
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
};

}  // namespace panicle3d::segmentation3d
