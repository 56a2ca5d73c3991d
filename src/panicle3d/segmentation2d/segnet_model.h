#pragma once
// A SegNet (either size) with its weights, behind an opaque handle so that only the two
// torch translation units (segnet_model_torch.cc, train_torch.cc) include <torch/torch.h>.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "panicle3d/segmentation2d/architecture.h"

namespace panicle3d::segmentation2d {

class SegNetModel {
 public:
  // Fresh He-initialised weights drawn after torch::manual_seed(seed): same seed, same model.
  static SegNetModel Create(Architecture architecture, std::uint64_t seed);
  // Reads a model written by Save (or a training checkpoint). Throws InputError naming the
  // file when it is missing, not a panicle3d model, corrupt, its tensors do not fit the
  // architecture it names, or (when `expected` is given) it is of another architecture.
  static SegNetModel Load(const std::filesystem::path& path, std::optional<Architecture> expected = std::nullopt);
  // Writes the weights and metadata atomically.
  void Save(const std::filesystem::path& path) const;

  SegNetModel(SegNetModel&&) noexcept;
  SegNetModel& operator=(SegNetModel&&) noexcept;
  ~SegNetModel();

  Architecture architecture() const;
  std::int64_t CountParameters() const;  // from the torch module, to cross-check ComputeStats

  // The size of the images the model was trained on: inference must see grains at the
  // same pixel scale, so `segment` decodes images at the reduction that matches it.
  cv::Size training_image_size() const;
  void set_training_image_size(cv::Size size);

  // CPU intra-op threads for torch (0 = leave torch's default, one per core).
  static void SetThreads(int threads);

  // Tiles are CV_8UC3 BGR, kTileWidth x kTileHeight. Returns, per tile, the panicle
  // probability as CV_8UC1 (0..255), in inference mode (BN running statistics).
  std::vector<cv::Mat> PredictPanicleProbability(const std::vector<cv::Mat>& tiles) const;

  struct Impl;  // defined in segnet_module_torch.h
  Impl& impl() { return *impl_; }
  const Impl& impl() const { return *impl_; }
  explicit SegNetModel(std::unique_ptr<Impl> impl);

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace panicle3d::segmentation2d
