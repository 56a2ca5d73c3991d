// libtorch implementation of SegNetModel: the module, file format and batched inference.
#include <algorithm>
#include <system_error>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/segmentation2d/segnet_module_torch.h"

namespace panicle3d::segmentation2d {
namespace {

constexpr const char* kFormatKey = "panicle3d_format";
// -2: segnet-lite is {32,32}-64-64-64 (models/README.md); -1 files hold an older
// 16-32-64-64 layout, which this code cannot load.
constexpr const char* kFormat = "panicle3d-segnet-2";

torch::nn::Conv2d MakeConv(int in, int out, bool bias, int stride = 1) {
  torch::nn::Conv2d conv(torch::nn::Conv2dOptions(in, out, 3).padding(1).stride(stride).bias(bias));
  torch::nn::init::kaiming_normal_(conv->weight, 0.0, torch::kFanOut, torch::kReLU);
  if (bias) torch::nn::init::zeros_(conv->bias);
  return conv;
}

}  // namespace

SegNetModuleImpl::SegNetModuleImpl(const ArchitectureSpec& spec) : stem_stride_(spec.stem_stride) {
  int channels = 3;
  for (std::size_t b = 0; b < spec.encoder_blocks.size(); ++b) {
    const std::vector<int>& block = spec.encoder_blocks[b];
    const int block_input = channels;
    std::vector<Layer> encoder_block, decoder_block;
    for (std::size_t i = 0; i < block.size(); ++i) {
      Layer layer;
      const std::string name = "enc" + std::to_string(b) + "_" + std::to_string(i);
      const int stride = b == 0 && i == 0 ? spec.stem_stride : 1;
      layer.conv = register_module(name + "_conv", MakeConv(channels, block[i], false, stride));
      layer.bn = register_module(name + "_bn", torch::nn::BatchNorm2d(block[i]));
      encoder_block.push_back(layer);
      channels = block[i];
    }
    for (std::size_t i = 0; i < block.size(); ++i) {
      const bool last = i + 1 == block.size();
      const bool classifier = last && b == 0;
      const int out = !last ? channels : (b == 0 ? kClasses : block_input);
      Layer layer;
      const std::string name = "dec" + std::to_string(b) + "_" + std::to_string(i);
      layer.conv = register_module(name + "_conv", MakeConv(channels, out, classifier));
      if (!classifier) layer.bn = register_module(name + "_bn", torch::nn::BatchNorm2d(out));
      decoder_block.push_back(layer);
    }
    encoder_.push_back(std::move(encoder_block));
    decoder_.push_back(std::move(decoder_block));
  }
}

torch::Tensor SegNetModuleImpl::forward(torch::Tensor x) {
  const std::vector<int64_t> input_size{x.size(2), x.size(3)};
  std::vector<torch::Tensor> indices;
  std::vector<std::vector<int64_t>> sizes;
  for (auto& block : encoder_) {
    for (auto& layer : block) x = torch::relu(layer.bn(layer.conv(x)));
    sizes.push_back({x.size(2), x.size(3)});
    auto pooled = torch::max_pool2d_with_indices(x, {2, 2}, {2, 2});
    x = std::get<0>(pooled);
    indices.push_back(std::get<1>(pooled));
  }
  for (int b = static_cast<int>(decoder_.size()) - 1; b >= 0; --b) {
    // Unpooling to the recorded size restores odd sizes that pooling floored (360 -> 22 -> 45).
    x = torch::max_unpool2d(x, indices[b], sizes[b]);
    for (auto& layer : decoder_[b]) {
      x = layer.conv(x);
      if (layer.bn) x = torch::relu(layer.bn(x));
    }
  }
  if (stem_stride_ == 1) return x;
  namespace F = torch::nn::functional;
  return F::interpolate(x, F::InterpolateFuncOptions().size(input_size).mode(torch::kBilinear).align_corners(false));
}

torch::Tensor TilesToTensor(const std::vector<cv::Mat>& tiles) {
  const int64_t n = static_cast<int64_t>(tiles.size());
  torch::Tensor batch = torch::empty({n, 3, kTileHeight, kTileWidth}, torch::kFloat32);
  float* out = batch.data_ptr<float>();
  const int64_t plane = static_cast<int64_t>(kTileWidth) * kTileHeight;
  for (int64_t t = 0; t < n; ++t) {
    const cv::Mat& tile = tiles[t];
    if (tile.type() != CV_8UC3 || tile.cols != kTileWidth || tile.rows != kTileHeight) {
      ThrowInternalError("tile {} is not {}x{} 8-bit BGR", t, kTileWidth, kTileHeight);
    }
    float* r = out + t * 3 * plane;
    float* g = r + plane;
    float* bl = g + plane;
    for (int y = 0; y < kTileHeight; ++y) {
      const unsigned char* row = tile.ptr<unsigned char>(y);
      const int64_t o = static_cast<int64_t>(y) * kTileWidth;
      for (int x = 0; x < kTileWidth; ++x) {
        bl[o + x] = row[3 * x] * (1.0f / 255.0f);
        g[o + x] = row[3 * x + 1] * (1.0f / 255.0f);
        r[o + x] = row[3 * x + 2] * (1.0f / 255.0f);
      }
    }
  }
  return batch;
}

void WriteModel(const SegNetModel::Impl& model, torch::serialize::OutputArchive& archive) {
  archive.write(kFormatKey, c10::IValue(std::string(kFormat)));
  archive.write("architecture", c10::IValue(ToString(model.architecture)));
  archive.write("training_image_width", c10::IValue(static_cast<int64_t>(model.training_image_size.width)));
  archive.write("training_image_height", c10::IValue(static_cast<int64_t>(model.training_image_size.height)));
  torch::NoGradGuard no_grad;
  for (const auto& p : model.module->named_parameters()) archive.write("param." + p.key(), p.value());
  for (const auto& b : model.module->named_buffers()) archive.write("buffer." + b.key(), b.value(), true);
}

std::unique_ptr<SegNetModel::Impl> ReadModel(torch::serialize::InputArchive& archive, const std::string& source) {
  c10::IValue format, architecture, width, height;
  if (archive.try_read(kFormatKey, format) && format.isString() && format.toStringRef() == "panicle3d-segnet-1") {
    ThrowInputError("{}: a model of an older panicle3d (panicle3d-segnet-1, an older segnet-lite layout); retrain it "
                    "with panicle3d train or use the shipped models/segnet-lite.pt",
                    source);
  }
  if (!archive.try_read(kFormatKey, format) || !format.isString() || format.toStringRef() != kFormat) {
    ThrowInputError("{}: not a panicle3d SegNet model ({}); give a file written by panicle3d train", source, kFormat);
  }
  if (!archive.try_read("architecture", architecture) || !architecture.isString() ||
      !archive.try_read("training_image_width", width) || !width.isInt() ||
      !archive.try_read("training_image_height", height) || !height.isInt()) {
    ThrowInputError("{}: model metadata is missing or damaged; retrain or re-copy the model", source);
  }
  auto model = std::make_unique<SegNetModel::Impl>();
  model->architecture = ParseArchitecture(architecture.toStringRef(), source);
  model->module = SegNetModule(SpecOf(model->architecture));
  model->training_image_size = {static_cast<int>(width.toInt()), static_cast<int>(height.toInt())};
  torch::NoGradGuard no_grad;
  // Read every tensor by name and check its shape: torch's own Module::load would adopt
  // a tensor of another shape silently.
  auto read_into = [&](const std::string& key, torch::Tensor& target, bool is_buffer) {
    torch::Tensor stored;
    if (!archive.try_read(key, stored, is_buffer)) {
      ThrowInputError("{}: tensor '{}' of a {} model is missing; the file is damaged or of another architecture",
                      source, key, ToString(model->architecture));
    }
    if (stored.sizes() != target.sizes() || stored.scalar_type() != target.scalar_type()) {
      ThrowInputError("{}: tensor '{}' has shape {} but a {} model needs {}; the file is of another architecture",
                      source, key, c10::str(stored.sizes()), ToString(model->architecture), c10::str(target.sizes()));
    }
    target.copy_(stored);
  };
  for (auto& p : model->module->named_parameters()) read_into("param." + p.key(), p.value(), false);
  for (auto& b : model->module->named_buffers()) read_into("buffer." + b.key(), b.value(), true);
  return model;
}

torch::serialize::InputArchive OpenArchive(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    ThrowInputError("{}: is a folder, not a model file; give the .pt file panicle3d train wrote", path.string());
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    ThrowInputError("{}: model file not found; check the path or run panicle3d train", path.string());
  }
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path.string());
  } catch (const c10::Error&) {
    ThrowInputError("{}: cannot read the model (corrupt or not a torch archive); retrain or re-copy it", path.string());
  }
  return archive;
}

SegNetModel::SegNetModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SegNetModel::SegNetModel(SegNetModel&&) noexcept = default;
SegNetModel& SegNetModel::operator=(SegNetModel&&) noexcept = default;
SegNetModel::~SegNetModel() = default;

SegNetModel SegNetModel::Create(Architecture architecture, std::uint64_t seed) {
  torch::manual_seed(seed);
  auto impl = std::make_unique<Impl>();
  impl->architecture = architecture;
  impl->module = SegNetModule(SpecOf(architecture));
  return SegNetModel(std::move(impl));
}

SegNetModel SegNetModel::Load(const std::filesystem::path& path, std::optional<Architecture> expected) {
  torch::serialize::InputArchive archive = OpenArchive(path);
  std::unique_ptr<Impl> impl;
  try {
    impl = ReadModel(archive, path.string());
  } catch (const c10::Error&) {
    ThrowInputError("{}: the model's tensors cannot be read (damaged file); retrain or re-copy it", path.string());
  }
  if (expected && impl->architecture != *expected) {
    ThrowInputError("{}: model is a {} but a {} is needed; give a {} model", path.string(),
                    ToString(impl->architecture), ToString(*expected), ToString(*expected));
  }
  return SegNetModel(std::move(impl));
}

void SaveArchive(torch::serialize::OutputArchive& archive, const std::filesystem::path& path) {
  WriteFileAtomically(path, [&](const std::filesystem::path& temp) {
    try {
      archive.save_to(temp.string());
    } catch (const c10::Error& e) {
      // what() carries a multi-line C++ backtrace; the first line says what failed.
      const std::string message = e.what_without_backtrace();
      ThrowInternalError("{}: cannot write ({}); check the disk and the folder", path.string(),
                         message.substr(0, message.find('\n')));
    }
  });
}

void SegNetModel::Save(const std::filesystem::path& path) const {
  torch::serialize::OutputArchive archive;
  WriteModel(*impl_, archive);
  SaveArchive(archive, path);
}

Architecture SegNetModel::architecture() const { return impl_->architecture; }

std::int64_t SegNetModel::CountParameters() const {
  std::int64_t count = 0;
  for (const auto& p : impl_->module->parameters()) count += p.numel();
  return count;
}

cv::Size SegNetModel::training_image_size() const { return impl_->training_image_size; }
void SegNetModel::set_training_image_size(cv::Size size) { impl_->training_image_size = size; }

void SegNetModel::SetThreads(int threads) {
  if (threads > 0) torch::set_num_threads(threads);
}

std::vector<cv::Mat> SegNetModel::PredictPanicleProbability(const std::vector<cv::Mat>& tiles) const {
  std::vector<cv::Mat> out;
  if (tiles.empty()) return out;
  torch::InferenceMode inference;
  impl_->module->eval();
  const torch::Tensor logits = impl_->module->forward(TilesToTensor(tiles));
  // softmax over 2 classes = sigmoid of the logit difference.
  const torch::Tensor probability =
      (torch::sigmoid(logits.select(1, 1) - logits.select(1, 0)) * 255.0f + 0.5f).to(torch::kUInt8).contiguous();
  const unsigned char* data = probability.data_ptr<unsigned char>();
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    cv::Mat tile(kTileHeight, kTileWidth, CV_8UC1);
    std::copy(data + t * kTileWidth * kTileHeight, data + (t + 1) * kTileWidth * kTileHeight, tile.data);
    out.push_back(tile);
  }
  return out;
}

}  // namespace panicle3d::segmentation2d
