#pragma once
// Internal to the torch translation units: the libtorch SegNet module and the archive
// layout of model files. Never include this from a non-torch file.
#include <filesystem>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "panicle3d/segmentation2d/segnet_model.h"

namespace panicle3d::segmentation2d {

// Encoder convs (BN + ReLU) with 2x2 max-pools whose indices drive the decoder's
// max-unpooling (SegNet's defining trait), mirrored decoder, 2-class logits.
class SegNetModuleImpl : public torch::nn::Module {
 public:
  explicit SegNetModuleImpl(const ArchitectureSpec& spec);
  torch::Tensor forward(torch::Tensor x);  // [N,3,H,W] float in 0..1 -> [N,kClasses,H,W] logits

 private:
  struct Layer {
    torch::nn::Conv2d conv{nullptr};
    torch::nn::BatchNorm2d bn{nullptr};  // null for the classifier
  };
  std::vector<std::vector<Layer>> encoder_, decoder_;  // decoder_[b] mirrors encoder_[b]
  int stem_stride_ = 1;
};
TORCH_MODULE(SegNetModule);

struct SegNetModel::Impl {
  Architecture architecture = Architecture::kSegNetLite;
  SegNetModule module{nullptr};
  cv::Size training_image_size;
};

// BGR uint8 tiles -> [N,3,H,W] float RGB in 0..1.
torch::Tensor TilesToTensor(const std::vector<cv::Mat>& tiles);

// Model weights and metadata into / out of an archive (files and checkpoints share it).
void WriteModel(const SegNetModel::Impl& model, torch::serialize::OutputArchive& archive);
// `source` names the file in errors. Throws InputError as SegNetModel::Load documents.
std::unique_ptr<SegNetModel::Impl> ReadModel(torch::serialize::InputArchive& archive, const std::string& source);
// Loads an archive file, turning torch's errors into InputError naming the file.
torch::serialize::InputArchive OpenArchive(const std::filesystem::path& path);
// Writes `archive` to `path` atomically; a failed write is a one-line error naming `path`.
void SaveArchive(torch::serialize::OutputArchive& archive, const std::filesystem::path& path);

}  // namespace panicle3d::segmentation2d
