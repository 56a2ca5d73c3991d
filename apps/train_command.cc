// panicle3d train: parses options into TrainOptions and prints the per-epoch history.
#include <fmt/format.h>

#include "cli_common.h"
#include "panicle3d/segmentation2d/architecture.h"
#include "panicle3d/segmentation2d/train.h"

namespace panicle3d::cli {

void RegisterTrain(CLI::App& app, const GlobalFlags& flags, Action* action) {
  namespace seg = segmentation2d;
  auto options = std::make_shared<seg::TrainOptions>();
  auto arch = std::make_shared<std::string>("segnet-lite");
  auto weighting = std::make_shared<std::string>("none");
  auto schedule = std::make_shared<std::string>("constant");
  CLI::App* cmd = app.add_subcommand("train", "train the 2D panicle SegNet on images and panicle label masks");
  cmd->add_option("--images", options->images_dir, "folder of training images")->required();
  cmd->add_option("--labels", options->labels_dir, "folder of <stem>.png panicle masks (0/255 or 0/1)")->required();
  cmd->add_option("--silhouettes", options->silhouettes_dir,
                  "folder of <stem>.png plant silhouettes: the loss counts plant pixels only (inference masks its "
                  "output with the silhouette); default: every pixel, as the paper");
  cmd->add_option("--out", options->out_path, "model file to write; the checkpoint is <out>.ckpt")->required();
  cmd->add_option("--arch", *arch, "segnet-lite (default) or segnet (paper, VGG16)");
  cmd->add_option("--epochs", options->epochs, "epochs (paper: 100)");
  cmd->add_option("--lr", options->learning_rate, "SGD learning rate (paper: 0.001)");
  cmd->add_option("--lr-schedule", *schedule, "constant (default, paper) or poly: lr x (1 - done share)^0.9");
  cmd->add_option("--momentum", options->momentum, "SGD momentum (paper: 0.9)");
  cmd->add_option("--val-fraction", options->validation_fraction, "share of images for validation (default 0.1)");
  cmd->add_option("--batch", options->batch_size, "tiles per SGD step (default 4)");
  cmd->add_option("--class-weighting", *weighting, "median-frequency or none (default)");
  cmd->add_flag("--augment", options->augment, "random flips and colour jitter");
  cmd->add_option("--background-tiles", options->background_tile_fraction,
                  "share of panicle-free tiles kept (default 1 = paper)");
  cmd->add_option("--image-width", options->image_width,
                  "decode every image this wide (at 1/1, 1/2, 1/4 or 1/8, as segment does), so views of several "
                  "resolutions train one model at one scale (default: images as they are)");
  cmd->add_option("--seed", options->seed, "random seed: same seed, same model");
  cmd->add_option("--resume", options->resume_path, "continue from a checkpoint <model>.ckpt");
  cmd->add_option("--threads", options->threads, "torch CPU threads (default: one per core)");

  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      options->architecture = seg::ParseArchitecture(*arch);
      options->class_weighting = seg::ParseClassWeighting(*weighting);
      options->learning_rate_schedule = seg::ParseLearningRateSchedule(*schedule);
      StderrProgress progress(flags.quiet);
      const seg::TrainResult r = seg::Train(*options, progress.AsCallback());
      fmt::print("trained {} ({} parameters) -> {}\n", seg::ToString(options->architecture), r.parameters,
                 options->out_path.string());
      fmt::print("  data       {} training images ({} tiles), {} validation images ({} tiles)\n", r.train_images,
                 r.train_tiles, r.validation_images, r.validation_tiles);
      fmt::print("  weights    background {:.3f}, panicle {:.3f}\n", r.class_weights[0], r.class_weights[1]);
      for (const seg::EpochStats& e : r.epochs) {
        fmt::print("  epoch {:4d}  loss {:.4f}  validation IoU {:.3f}  {:.1f} s\n", e.epoch, e.loss, e.validation_iou,
                   e.seconds);
      }
      fmt::print("  seconds    {:.1f}\n", r.seconds);
    };
  });
}

}  // namespace panicle3d::cli
