#pragma once
// Trains a SegNet on image/label folders (paper section 2.3): paper patching, SGD with
// momentum, optional median-frequency class weights and augmentation, a checkpoint every
// epoch. Deterministic for a given seed (data order and augmentation depend only on the
// seed and the epoch, so a resumed run continues exactly as an uninterrupted one).
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "panicle3d/core/progress.h"
#include "panicle3d/segmentation2d/architecture.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::segmentation2d {

enum class ClassWeighting { kNone, kMedianFrequency };

// kPoly: lr x (1 - (epoch - 1) / epochs)^0.9, set at the start of each epoch (the "poly"
// decay of DeepLab/PSPNet); it lets a large initial rate settle into a minimum.
enum class LearningRateSchedule { kConstant, kPoly };

struct TrainOptions {
  std::filesystem::path images_dir;       // training images (required)
  std::filesystem::path labels_dir;       // <stem>.png panicle masks (required)
  std::filesystem::path silhouettes_dir;  // <stem>.png plant silhouettes: loss only on plant pixels (empty: all, paper)
  std::filesystem::path out_path;         // model file (required); the checkpoint is <out>.ckpt
  Architecture architecture = Architecture::kSegNetLite;                          // default segnet-lite
  int epochs = 100;                                                               // paper: 100
  double learning_rate = 0.001;                                                   // paper: 0.001
  LearningRateSchedule learning_rate_schedule = LearningRateSchedule::kConstant;  // paper: constant
  double momentum = 0.9;                                                          // paper: 0.9
  double validation_fraction = 0.1;                        // share of images (not tiles) held out for validation IoU
  int batch_size = 4;                                      // tiles per SGD step
  ClassWeighting class_weighting = ClassWeighting::kNone;  // SegNet's median-frequency balancing is optional
  bool augment = false;                                    // random horizontal flips and brightness/colour jitter
  double background_tile_fraction = 1.0;                   // share of panicle-free tiles kept (paper: all)
  int image_width = 0;                // decode every image this wide (TrainingSetOptions); 0 = as they are
  std::uint64_t seed = 1;             // weights, split, data order, augmentation
  std::filesystem::path resume_path;  // checkpoint to continue from (empty: start afresh)
  int threads = 0;                    // torch CPU threads, 0 = one per core

  void Declare(OptionSet& set);
  void Check() const;
};

struct EpochStats {
  int epoch = 0;              // 1-based
  double loss = 0;            // mean training loss of the epoch
  double validation_iou = 0;  // panicle IoU on the validation tiles (training tiles if none)
  double seconds = 0;
};

struct TrainResult {
  std::vector<EpochStats> epochs;  // including those done before a resume
  int train_images = 0, validation_images = 0, train_tiles = 0, validation_tiles = 0;
  std::array<double, 2> class_weights{1.0, 1.0};
  std::int64_t parameters = 0;
  double seconds = 0;  // this run
};

// Writes out_path (the model after the last epoch) and <out_path>.ckpt (model, optimiser
// state and history) atomically after every epoch. Progress: "train epoch k/N" over the
// batches, then a finished stage "epoch k/N: loss L, validation IoU V" per epoch.
// The learning rate of a 1-based epoch under options' schedule.
double LearningRateOfEpoch(const TrainOptions& options, int epoch);

TrainResult Train(const TrainOptions& options, const ProgressCallback& progress = {});

}  // namespace panicle3d::segmentation2d
