// panicle3d train: a SegNet with the declared options of segmentation2d::TrainOptions, and
// the per-epoch history.
#include <fmt/format.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/segmentation2d/architecture.h"
#include "panicle3d/segmentation2d/train.h"

namespace panicle3d::cli {

void RegisterTrain(CLI::App& app, const GlobalFlags& flags, Action* action) {
  namespace seg = segmentation2d;
  auto options = std::make_shared<seg::TrainOptions>();
  CLI::App* cmd = app.add_subcommand("train", "train the 2D panicle SegNet on images and panicle label masks");
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(options.get()), false);

  cmd->callback([=, &flags]() {
    *action = [=, &flags]() {
      const OptionSet set = OptionSet::Declared(options.get());
      WithFlagErrors(set, [&] {
        ApplyFlags(*declared, options.get(), "train");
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
      });
    };
  });
}

}  // namespace panicle3d::cli
