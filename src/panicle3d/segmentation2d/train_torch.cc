// The SGD loop of Train; data loading and patching live in training_data.cc (no torch).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"
#include "panicle3d/segmentation2d/segnet_module_torch.h"
#include "panicle3d/segmentation2d/train.h"
#include "panicle3d/segmentation2d/training_data.h"

namespace panicle3d::segmentation2d {
namespace {

namespace fs = std::filesystem;

// Random stream for one epoch: a function of (seed, epoch) only, so resuming at epoch k
// reproduces the uninterrupted run.
std::mt19937_64 EpochRandom(std::uint64_t seed, int epoch) {
  std::seed_seq sequence{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                         static_cast<std::uint32_t>(epoch), 0x5e9e7u};
  return std::mt19937_64(sequence);
}

constexpr double kBatchNormMomentum = 0.1;  // torch's default, which the modules are built with

void SetBatchNormMomentum(SegNetModuleImpl& module, double momentum) {
  for (const auto& child : module.modules(/*include_self=*/false)) {
    if (auto* bn = child->as<torch::nn::BatchNorm2dImpl>()) bn->options.momentum(momentum);
  }
}

// Pixels outside a tile's loss mask get kIgnoredLabel, which cross_entropy skips (its
// default ignore_index).
constexpr int64_t kIgnoredLabel = -100;

torch::Tensor LabelsToTensor(const std::vector<cv::Mat>& labels, const std::vector<cv::Mat>& loss_masks) {
  const int64_t n = static_cast<int64_t>(labels.size());
  torch::Tensor target = torch::empty({n, kTileHeight, kTileWidth}, torch::kLong);
  int64_t* out = target.data_ptr<int64_t>();
  for (int64_t t = 0; t < n; ++t) {
    const cv::Mat& mask = loss_masks[t];
    for (int y = 0; y < kTileHeight; ++y) {
      const unsigned char* row = labels[t].ptr<unsigned char>(y);
      const unsigned char* counted = mask.empty() ? nullptr : mask.ptr<unsigned char>(y);
      for (int x = 0; x < kTileWidth; ++x) *out++ = counted && !counted[x] ? kIgnoredLabel : (row[x] ? 1 : 0);
    }
  }
  return target;
}

// Panicle IoU of argmax predictions over all given tiles.
double PanicleIou(SegNetModule& module, const std::vector<const LabelledTile*>& tiles, int batch_size) {
  torch::InferenceMode inference;
  module->eval();
  std::int64_t intersection = 0, union_count = 0;
  for (std::size_t start = 0; start < tiles.size(); start += batch_size) {
    std::vector<cv::Mat> images, labels, loss_masks;
    for (std::size_t i = start; i < std::min(tiles.size(), start + batch_size); ++i) {
      images.push_back(tiles[i]->image);
      labels.push_back(tiles[i]->label);
      loss_masks.push_back(tiles[i]->loss_mask);
    }
    // As inference does, only pixels inside the loss mask (the silhouette) can be panicle.
    const torch::Tensor target = LabelsToTensor(labels, loss_masks);
    const torch::Tensor predicted =
        module->forward(TilesToTensor(images)).argmax(1).to(torch::kBool) & (target != kIgnoredLabel);
    const torch::Tensor truth = target == 1;
    intersection += (predicted & truth).sum().item<int64_t>();
    union_count += (predicted | truth).sum().item<int64_t>();
  }
  return union_count == 0 ? 1.0 : double(intersection) / double(union_count);
}

// SegNet's median-frequency balancing: freq(c) = pixels of c / pixels of the tiles that
// contain c; weight(c) = median(freq) / freq(c). Only pixels the loss counts are counted.
std::array<double, 2> MedianFrequencyWeights(const std::vector<const LabelledTile*>& tiles) {
  std::array<double, 2> class_pixels{0, 0}, present_pixels{0, 0};
  for (const LabelledTile* tile : tiles) {
    const LossPixelCounts pixels = CountLossPixels(*tile);
    const double total = static_cast<double>(pixels.counted), panicle = static_cast<double>(pixels.panicle);
    const std::array<double, 2> count{total - panicle, panicle};
    for (int c = 0; c < 2; ++c) {
      if (count[c] > 0) {
        class_pixels[c] += count[c];
        present_pixels[c] += total;
      }
    }
  }
  if (class_pixels[1] == 0) ThrowOptionError("labels", "no panicle pixel in the training tiles; check the masks");
  const double f0 = class_pixels[0] / present_pixels[0], f1 = class_pixels[1] / present_pixels[1];
  const double median = 0.5 * (f0 + f1);  // the median of two values
  return {median / f0, median / f1};
}

void WriteCheckpoint(const fs::path& path, const SegNetModel::Impl& model, torch::optim::SGD& optimizer,
                     const std::vector<EpochStats>& history) {
  torch::serialize::OutputArchive archive;
  WriteModel(model, archive);
  torch::serialize::OutputArchive optimizer_archive;
  optimizer.save(optimizer_archive);
  archive.write("optimizer", optimizer_archive);
  torch::Tensor table = torch::zeros({static_cast<int64_t>(history.size()), 4}, torch::kFloat64);
  for (std::size_t i = 0; i < history.size(); ++i) {
    table[i][0] = history[i].epoch;
    table[i][1] = history[i].loss;
    table[i][2] = history[i].validation_iou;
    table[i][3] = history[i].seconds;
  }
  archive.write("history", table, true);
  SaveArchive(archive, path);
}

}  // namespace

double LearningRateOfEpoch(const TrainOptions& options, int epoch) {
  if (options.learning_rate_schedule == LearningRateSchedule::kConstant) return options.learning_rate;
  // A function of the epoch alone keeps --resume exact.
  const double progress = static_cast<double>(epoch - 1) / static_cast<double>(options.epochs);
  return options.learning_rate * std::pow(1.0 - progress, 0.9);
}

TrainResult Train(const TrainOptions& options, const ProgressCallback& progress) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  EnsureWritableDirectory(options.out_path.parent_path().empty() ? fs::path(".") : options.out_path.parent_path(),
                          "`out`");
  // Both files are written only after the first epoch: a name that cannot be written must
  // fail now, not after hours of training.
  CheckWritableFile(options.out_path);
  CheckWritableFile(fs::path(options.out_path.string() + ".ckpt"));
  SegNetModel::SetThreads(options.threads);
  TrainingSetOptions data_options;
  data_options.images_dir = options.images_dir;
  data_options.labels_dir = options.labels_dir;
  data_options.silhouettes_dir = options.silhouettes_dir;
  data_options.background_tile_fraction = options.background_tile_fraction;
  data_options.image_width = options.image_width;
  data_options.seed = options.seed;
  const TrainingSet set = LoadTrainingSet(data_options, progress);

  // Split by image, so validation tiles are not neighbours of training tiles.
  const int image_count = static_cast<int>(set.image_names.size());
  std::vector<int> order(image_count);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 split_random(options.seed);
  std::shuffle(order.begin(), order.end(), split_random);
  int validation_count = static_cast<int>(std::ceil(options.validation_fraction * image_count));
  if (image_count < 2) validation_count = 0;
  validation_count = std::min(validation_count, image_count - 1);
  const std::vector<int> validation_images(order.begin(), order.begin() + validation_count);
  const std::vector<int> train_images(order.begin() + validation_count, order.end());
  const std::vector<const LabelledTile*> train_tiles = TilesOfImages(set, train_images);
  const std::vector<const LabelledTile*> validation_tiles =
      validation_images.empty() ? train_tiles : TilesOfImages(set, validation_images);
  if (train_tiles.empty()) ThrowInputError("{}: no training tile left after the split", options.images_dir.string());

  TrainResult result;
  result.train_images = static_cast<int>(train_images.size());
  result.validation_images = validation_count;
  result.train_tiles = static_cast<int>(train_tiles.size());
  result.validation_tiles = validation_images.empty() ? 0 : static_cast<int>(validation_tiles.size());
  if (options.class_weighting == ClassWeighting::kMedianFrequency) result.class_weights = MedianFrequencyWeights(train_tiles);

  SegNetModel model = SegNetModel::Create(options.architecture, options.seed);
  model.set_training_image_size(set.image_size);
  SegNetModule& module = model.impl().module;
  torch::optim::SGD optimizer(module->parameters(),
                              torch::optim::SGDOptions(options.learning_rate).momentum(options.momentum));
  int first_epoch = 1;
  if (!options.resume_path.empty()) {
    torch::serialize::InputArchive archive = OpenArchive(options.resume_path);
    try {
      std::unique_ptr<SegNetModel::Impl> resumed = ReadModel(archive, options.resume_path.string());
      if (resumed->architecture != options.architecture) {
        ThrowOptionError("resume", "{}: checkpoint is a {} model but `arch` is {}; use the same architecture",
                        options.resume_path.string(), ToString(resumed->architecture), ToString(options.architecture));
      }
      torch::NoGradGuard no_grad;
      auto source = resumed->module->named_parameters();
      for (auto& p : module->named_parameters()) p.value().copy_(source[p.key()]);
      auto source_buffers = resumed->module->named_buffers();
      for (auto& b : module->named_buffers()) b.value().copy_(source_buffers[b.key()]);
      torch::serialize::InputArchive optimizer_archive;
      torch::Tensor table;
      if (!archive.try_read("optimizer", optimizer_archive) || !archive.try_read("history", table, true)) {
        ThrowOptionError("resume", "{}: not a training checkpoint (a plain model file?); give <model>.ckpt",
                        options.resume_path.string());
      }
      optimizer.load(optimizer_archive);
      for (int64_t i = 0; i < table.size(0); ++i) {
        result.epochs.push_back({static_cast<int>(table[i][0].item<double>()), table[i][1].item<double>(),
                                 table[i][2].item<double>(), table[i][3].item<double>()});
      }
    } catch (const c10::Error&) {
      ThrowOptionError("resume", "{}: the checkpoint is damaged; start afresh without `resume`",
                      options.resume_path.string());
    }
    first_epoch = static_cast<int>(result.epochs.size()) + 1;
  }
  result.parameters = model.CountParameters();
  const torch::Tensor class_weights =
      torch::tensor({result.class_weights[0], result.class_weights[1]}, torch::kFloat32);
  const fs::path checkpoint_path = fs::path(options.out_path.string() + ".ckpt");

  for (int epoch = first_epoch; epoch <= options.epochs; ++epoch) {
    const auto epoch_start = std::chrono::steady_clock::now();
    std::mt19937_64 random = EpochRandom(options.seed, epoch);
    std::vector<std::size_t> permutation(train_tiles.size());
    std::iota(permutation.begin(), permutation.end(), 0);
    std::shuffle(permutation.begin(), permutation.end(), random);
    const double learning_rate = LearningRateOfEpoch(options, epoch);
    for (auto& group : optimizer.param_groups()) {
      static_cast<torch::optim::SGDOptions&>(group.options()).lr(learning_rate);
    }
    module->train();
    double loss_sum = 0;
    const std::size_t batches = (permutation.size() + options.batch_size - 1) / options.batch_size;
    const std::string stage = fmt::format("train epoch {}/{}", epoch, options.epochs);
    for (std::size_t batch = 0; batch < batches; ++batch) {
      std::vector<cv::Mat> images, labels, loss_masks;
      for (std::size_t i = batch * options.batch_size;
           i < std::min(permutation.size(), (batch + 1) * options.batch_size); ++i) {
        const LabelledTile& stored = *train_tiles[permutation[i]];
        const LabelledTile tile = options.augment ? AugmentTile(stored, random) : stored;
        images.push_back(tile.image);
        labels.push_back(tile.label);
        loss_masks.push_back(tile.loss_mask);
      }
      optimizer.zero_grad();
      // BatchNorm's running statistics start at mean 0 / variance 1 and forget that start
      // by 0.9 per step, while the first layer's activations of 0..1 pixels have a variance
      // near 0.01: evaluation would be off for the first ~50 steps (and a short fine-tune
      // would never recover). A fresh run therefore takes its first batch's statistics whole.
      const bool first_step = epoch == 1 && batch == 0;
      if (first_step) SetBatchNormMomentum(*module, 1.0);
      const torch::Tensor logits = module->forward(TilesToTensor(images));
      if (first_step) SetBatchNormMomentum(*module, kBatchNormMomentum);
      const torch::Tensor loss = torch::nn::functional::cross_entropy(
          logits, LabelsToTensor(labels, loss_masks),
          torch::nn::functional::CrossEntropyFuncOptions().weight(class_weights));
      loss.backward();
      optimizer.step();
      loss_sum += loss.item<double>();
      ReportProgress(progress, stage, batch + 1, batches);
    }
    EpochStats stats;
    stats.epoch = epoch;
    stats.loss = loss_sum / static_cast<double>(batches);
    stats.validation_iou = PanicleIou(module, validation_tiles, options.batch_size);
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start).count();
    result.epochs.push_back(stats);
    model.Save(options.out_path);
    WriteCheckpoint(checkpoint_path, model.impl(), optimizer, result.epochs);
    ReportProgress(progress,
                   fmt::format("epoch {}/{}: loss {:.4f}, validation IoU {:.3f}, {:.0f} s", epoch, options.epochs,
                               stats.loss, stats.validation_iou, stats.seconds),
                   1, 1);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace panicle3d::segmentation2d
