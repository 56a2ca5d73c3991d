// The declared options of `train` (core/options.h) and their checks.
#include <system_error>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"
#include "panicle3d/segmentation2d/train.h"

namespace panicle3d::segmentation2d {

namespace fs = std::filesystem;

void TrainOptions::Declare(OptionSet& set) {
  set.Path("images", &images_dir, PathRole::kInputFolder, "folder of training images");
  set.Path("labels", &labels_dir, PathRole::kInputFolder, "folder of <stem>.png panicle masks (0/255 or 0/1)");
  set.Path("silhouettes", &silhouettes_dir, PathRole::kInputFolder,
           "folder of <stem>.png plant silhouettes: the loss counts plant pixels only (inference masks its output "
           "with the silhouette); default: every pixel, as the paper");
  set.Path("out", &out_path, PathRole::kOutput, "model file to write; the checkpoint is <out>.ckpt");
  set.Enum("arch", &architecture, ArchitectureNames(), "segnet-lite or segnet (paper, VGG16)");
  set.Int("epochs", &epochs, "epochs (paper: 100)").Range(1, 100000);
  set.Number("lr", &learning_rate, "SGD learning rate (paper: 0.001)").Positive().Max(10, true);
  set.Enum("lr_schedule", &learning_rate_schedule,
           {{LearningRateSchedule::kConstant, "constant"}, {LearningRateSchedule::kPoly, "poly"}},
           "constant (paper) or poly: lr x (1 - done share)^0.9");
  set.Number("momentum", &momentum, "SGD momentum (paper: 0.9)").Min(0).Max(1, true);
  set.Number("val_fraction", &validation_fraction, "share of images for validation").Min(0).Max(1, true);
  set.Int("batch", &batch_size, "tiles per SGD step").Range(1, 1024);
  set.Enum("class_weighting", &class_weighting,
           {{ClassWeighting::kNone, "none"}, {ClassWeighting::kMedianFrequency, "median-frequency"}},
           "none or median-frequency (SegNet's class balancing)");
  set.Flag("augment", &augment, "random flips and colour jitter");
  set.Number("background_tiles", &background_tile_fraction, "share of panicle-free tiles kept (1: all, as the paper)")
      .Range(0, 1);
  set.Int("image_width", &image_width,
          "decode every image this wide (at 1/1, 1/2, 1/4 or 1/8, as segment does), so views of several resolutions "
          "train one model at one scale (0: images as they are)")
      .Range(0, 65536);
  set.Int("seed", &seed, "random seed: same seed, same model");
  set.Path("resume", &resume_path, PathRole::kInputFile, "continue from a checkpoint <model>.ckpt");
  set.Int("threads", &threads, "torch CPU threads (0: one per core)").Range(0, 1024);
}

void TrainOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (images_dir.empty()) ThrowOptionError("images", "give the folder of training images");
  if (labels_dir.empty()) ThrowOptionError("labels", "give the folder of panicle label masks");
  if (out_path.empty()) ThrowOptionError("out", "give the model file to write, e.g. model.pt");
  std::error_code ec;
  if (!resume_path.empty() && !fs::is_regular_file(resume_path, ec)) {
    ThrowOptionError("resume", "{}: checkpoint not found; give the <model>.ckpt of an earlier run",
                     resume_path.string());
  }
}

}  // namespace panicle3d::segmentation2d
