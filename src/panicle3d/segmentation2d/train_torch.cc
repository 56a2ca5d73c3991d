// The SGD loop of Train; data loading and patching live in training_data.cc, its other
// torch-free steps in train_steps.cc.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"
#include "panicle3d/segmentation2d/segnet_module_torch.h"
#include "panicle3d/segmentation2d/train.h"
#include "panicle3d/segmentation2d/train_steps.h"
#include "panicle3d/segmentation2d/training_data.h"

namespace panicle3d::segmentation2d {
namespace {

namespace fs = std::filesystem;

constexpr double kBatchNormMomentum = 0.1;  // torch's default, which the modules are built with

void SetBatchNormMomentum(SegNetModuleImpl& module, double momentum) {
  for (const auto& child : module.modules(/*include_self=*/false)) {
    if (auto* bn = child->as<torch::nn::BatchNorm2dImpl>()) bn->options.momentum(momentum);
  }
}

torch::Tensor LabelsToTensor(const std::vector<cv::Mat>& labels, const std::vector<cv::Mat>& loss_masks) {
  torch::Tensor target = torch::empty({static_cast<int64_t>(labels.size()), kTileHeight, kTileWidth}, torch::kLong);
  WriteLossTargets(labels, loss_masks, target.data_ptr<int64_t>());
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

fs::path CheckpointPath(const TrainOptions& options) { return fs::path(options.out_path.string() + ".ckpt"); }

// Both files are written only after the first epoch: a name that cannot be written must
// fail now, not after hours of training.
void CheckOutputsWritable(const TrainOptions& options) {
  EnsureWritableDirectory(options.out_path.parent_path().empty() ? fs::path(".") : options.out_path.parent_path(),
                          "`out`");
  CheckWritableFile(options.out_path);
  CheckWritableFile(CheckpointPath(options));
}

TrainingSet LoadTrainingSetFor(const TrainOptions& options, const ProgressCallback& progress) {
  TrainingSetOptions data_options;
  data_options.images_dir = options.images_dir;
  data_options.labels_dir = options.labels_dir;
  data_options.silhouettes_dir = options.silhouettes_dir;
  data_options.background_tile_fraction = options.background_tile_fraction;
  data_options.image_width = options.image_width;
  data_options.seed = options.seed;
  return LoadTrainingSet(data_options, progress);
}

// The tiles trained on and those validated on: the training tiles themselves when no
// image is held out.
struct SplitTiles {
  std::vector<const LabelledTile*> train, validation;
};
SplitTiles TilesOfSplit(const TrainingSet& set, const ImageSplit& split, const TrainOptions& options) {
  SplitTiles tiles;
  tiles.train = TilesOfImages(set, split.train);
  tiles.validation = split.validation.empty() ? tiles.train : TilesOfImages(set, split.validation);
  if (tiles.train.empty()) ThrowInputError("{}: no training tile left after the split", options.images_dir.string());
  return tiles;
}

// The result's account of the data: split sizes and, when asked for, class weights.
TrainResult DescribeData(const ImageSplit& split, const SplitTiles& tiles, const TrainOptions& options) {
  TrainResult result;
  result.train_images = static_cast<int>(split.train.size());
  result.validation_images = static_cast<int>(split.validation.size());
  result.train_tiles = static_cast<int>(tiles.train.size());
  result.validation_tiles = split.validation.empty() ? 0 : static_cast<int>(tiles.validation.size());
  if (options.class_weighting == ClassWeighting::kMedianFrequency)
    result.class_weights = MedianFrequencyWeights(tiles.train);
  return result;
}

// Weights, optimiser state and history (appended to `history`) from options.resume_path.
void ResumeFromCheckpoint(const TrainOptions& options, SegNetModule& module, torch::optim::SGD& optimizer,
                          std::vector<EpochStats>* history) {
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
      history->push_back({static_cast<int>(table[i][0].item<double>()), table[i][1].item<double>(),
                          table[i][2].item<double>(), table[i][3].item<double>()});
    }
  } catch (const c10::Error&) {
    ThrowOptionError("resume", "{}: the checkpoint is damaged; start afresh without `resume`",
                     options.resume_path.string());
  }
}

void SetLearningRate(torch::optim::SGD& optimizer, double learning_rate) {
  for (auto& group : optimizer.param_groups()) {
    static_cast<torch::optim::SGDOptions&>(group.options()).lr(learning_rate);
  }
}

// One SGD step on `batch`; returns its loss.
double TrainStep(SegNetModule& module, torch::optim::SGD& optimizer, const TileBatch& batch,
                 const torch::Tensor& class_weights, bool first_step) {
  optimizer.zero_grad();
  // BatchNorm's running statistics start at mean 0 / variance 1 and forget that start
  // by 0.9 per step, while the first layer's activations of 0..1 pixels have a variance
  // near 0.01: evaluation would be off for the first ~50 steps (and a short fine-tune
  // would never recover). A fresh run therefore takes its first batch's statistics whole.
  if (first_step) SetBatchNormMomentum(*module, 1.0);
  const torch::Tensor logits = module->forward(TilesToTensor(batch.images));
  if (first_step) SetBatchNormMomentum(*module, kBatchNormMomentum);
  const torch::Tensor loss =
      torch::nn::functional::cross_entropy(logits, LabelsToTensor(batch.labels, batch.loss_masks),
                                           torch::nn::functional::CrossEntropyFuncOptions().weight(class_weights));
  loss.backward();
  optimizer.step();
  return loss.item<double>();
}

// The SGD steps of one epoch over `tiles`; returns the mean loss.
double TrainEpoch(const TrainOptions& options, int epoch, const std::vector<const LabelledTile*>& tiles,
                  SegNetModule& module, torch::optim::SGD& optimizer, const torch::Tensor& class_weights,
                  const ProgressCallback& progress) {
  std::mt19937_64 random = EpochRandom(options.seed, epoch);
  const std::vector<std::size_t> order = EpochOrder(tiles.size(), random);
  SetLearningRate(optimizer, LearningRateOfEpoch(options, epoch));
  module->train();
  double loss_sum = 0;
  const std::size_t batches = (order.size() + options.batch_size - 1) / options.batch_size;
  const std::string stage = fmt::format("train epoch {}/{}", epoch, options.epochs);
  for (std::size_t batch = 0; batch < batches; ++batch) {
    const TileBatch step = TrainingBatch(tiles, order, batch, options.batch_size, options.augment, random);
    loss_sum += TrainStep(module, optimizer, step, class_weights, epoch == 1 && batch == 0);
    ReportProgress(progress, stage, batch + 1, batches);
  }
  return loss_sum / static_cast<double>(batches);
}

// Writes the model and the checkpoint after an epoch and reports the epoch.
void SaveEpoch(const TrainOptions& options, const SegNetModel& model, torch::optim::SGD& optimizer,
               const std::vector<EpochStats>& history, const ProgressCallback& progress) {
  model.Save(options.out_path);
  WriteCheckpoint(CheckpointPath(options), model.impl(), optimizer, history);
  const EpochStats& stats = history.back();
  ReportProgress(progress,
                 fmt::format("epoch {}/{}: loss {:.4f}, validation IoU {:.3f}, {:.0f} s", stats.epoch, options.epochs,
                             stats.loss, stats.validation_iou, stats.seconds),
                 1, 1);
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
  CheckOutputsWritable(options);
  SegNetModel::SetThreads(options.threads);
  const TrainingSet set = LoadTrainingSetFor(options, progress);
  const ImageSplit split =
      SplitImages(static_cast<int>(set.image_names.size()), options.validation_fraction, options.seed);
  const SplitTiles tiles = TilesOfSplit(set, split, options);
  TrainResult result = DescribeData(split, tiles, options);

  SegNetModel model = SegNetModel::Create(options.architecture, options.seed);
  model.set_training_image_size(set.image_size);
  SegNetModule& module = model.impl().module;
  torch::optim::SGD optimizer(module->parameters(),
                              torch::optim::SGDOptions(options.learning_rate).momentum(options.momentum));
  if (!options.resume_path.empty()) ResumeFromCheckpoint(options, module, optimizer, &result.epochs);
  result.parameters = model.CountParameters();
  const torch::Tensor class_weights =
      torch::tensor({result.class_weights[0], result.class_weights[1]}, torch::kFloat32);

  for (int epoch = static_cast<int>(result.epochs.size()) + 1; epoch <= options.epochs; ++epoch) {
    const auto epoch_start = std::chrono::steady_clock::now();
    EpochStats stats;
    stats.epoch = epoch;
    stats.loss = TrainEpoch(options, epoch, tiles.train, module, optimizer, class_weights, progress);
    stats.validation_iou = PanicleIou(module, tiles.validation, options.batch_size);
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start).count();
    result.epochs.push_back(stats);
    SaveEpoch(options, model, optimizer, result.epochs, progress);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace panicle3d::segmentation2d
