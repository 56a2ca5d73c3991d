#pragma once
// The two SegNet sizes as plain data (no torch), so the CLI, the benchmark and the model
// code agree on one description and FLOPs/parameters are computed from it, not quoted.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace panicle3d::segmentation2d {

// Tiles are 360 px wide and 480 px high: the paper's patch counts (1971x1815 -> 24,
// 4500x4000 -> 117, 6000x4000 -> 153) only come out with this orientation.
inline constexpr int kTileWidth = 360;
inline constexpr int kTileHeight = 480;
inline constexpr int kClasses = 2;  // 0 = not panicle, 1 = panicle

enum class Architecture {
  kSegNet,      // paper: VGG16 encoder (13 conv, 5 pools) and mirrored decoder, with BN
  kSegNetLite,  // default: stride-2 stem, 4 levels, {32,32}-64-64-64 channels, for CPU throughput
};

// "segnet" and "segnet-lite": the names of `train`'s `arch` option and of model files.
const std::vector<std::pair<Architecture, std::string>>& ArchitectureNames();
// The architecture a model file `source` names; InputError naming `source` otherwise.
Architecture ParseArchitecture(const std::string& name, const std::string& source);
std::string ToString(Architecture architecture);

// Encoder blocks, outermost first: each block is its conv output channels (3x3, pad 1,
// BN + ReLU), followed by a 2x2 max-pool whose indices the mirrored decoder block reuses
// for max-unpooling. The decoder mirrors each block's convs; a block's last decoder conv
// maps to the previous block's channels, and the outermost one to kClasses logits.
// With stem_stride 2 the first conv is strided and the logits are upsampled bilinearly
// by 2 at the end: the whole net then runs at quarter area, which on the reference BLAS
// is what makes CPU inference affordable (measured: see bench_segment).
struct ArchitectureSpec {
  std::vector<std::vector<int>> encoder_blocks;
  int stem_stride = 1;
};
ArchitectureSpec SpecOf(Architecture architecture);

struct ArchitectureStats {
  std::int64_t parameters = 0;  // weights, biases and BN affine parameters
  double flops_per_tile = 0;    // 2 x multiply-adds of the convolutions on one 480x360 tile
};
ArchitectureStats ComputeStats(Architecture architecture);

}  // namespace panicle3d::segmentation2d
