#include "panicle3d/segmentation2d/architecture.h"

#include "panicle3d/core/error.h"

namespace panicle3d::segmentation2d {

const std::vector<std::pair<Architecture, std::string>>& ArchitectureNames() {
  static const std::vector<std::pair<Architecture, std::string>> names{{Architecture::kSegNet, "segnet"},
                                                                       {Architecture::kSegNetLite, "segnet-lite"}};
  return names;
}

Architecture ParseArchitecture(const std::string& name, const std::string& source) {
  std::string known;
  for (const auto& [architecture, text] : ArchitectureNames()) {
    if (text == name) return architecture;
    known += (known.empty() ? "" : " or ") + text;
  }
  ThrowInputError("{}: unknown architecture '{}'; use {}", source, name, known);
}

std::string ToString(Architecture architecture) {
  for (const auto& [value, text] : ArchitectureNames()) {
    if (value == architecture) return text;
  }
  ThrowInternalError("architecture {} has no name", int(architecture));
}

ArchitectureSpec SpecOf(Architecture architecture) {
  if (architecture == Architecture::kSegNet) {
    return {{{64, 64}, {128, 128}, {256, 256, 256}, {512, 512, 512}, {512, 512, 512}}, 1};
  }
  return {{{32, 32}, {64}, {64}, {64}}, 2};
}

ArchitectureStats ComputeStats(Architecture architecture) {
  const ArchitectureSpec spec = SpecOf(architecture);
  ArchitectureStats stats;
  // Convs without bias are followed by BN (2 parameters per channel); the classifier has a bias.
  auto add_conv = [&stats](int in, int out, int width, int height, bool classifier) {
    stats.parameters += static_cast<std::int64_t>(in) * out * 9 + (classifier ? out : 2 * out);
    stats.flops_per_tile += 2.0 * 9.0 * in * out * width * height;
  };
  int width = kTileWidth / spec.stem_stride, height = kTileHeight / spec.stem_stride, channels = 3;
  for (std::size_t b = 0; b < spec.encoder_blocks.size(); ++b) {
    const std::vector<int>& block = spec.encoder_blocks[b];
    const int block_input = channels;
    for (int out : block) {
      add_conv(channels, out, width, height, false);
      channels = out;
    }
    // Decoder block at the same resolution: all convs keep the channels, the last maps to
    // the previous block's output (or to the class logits for the outermost block).
    const int decoder_output = b == 0 ? kClasses : block_input;
    for (std::size_t i = 0; i < block.size(); ++i) {
      const bool last = i + 1 == block.size();
      add_conv(channels, last ? decoder_output : channels, width, height, last && b == 0);
    }
    width /= 2;  // floor, as max-pooling does; unpooling restores the exact size
    height /= 2;
  }
  return stats;
}

}  // namespace panicle3d::segmentation2d
