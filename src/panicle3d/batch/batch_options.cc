// The declared options of `batch` itself (core/options.h) and their checks; the `run`
// options it forwards are `run`'s.
#include <unistd.h>

#include "panicle3d/batch/batch.h"
#include "panicle3d/batch/slurm.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"

namespace panicle3d::batch {
namespace fs = std::filesystem;

void BatchOptions::Declare(OptionSet& set) {
  set.Path("plants", &plants_root, PathRole::kInputFolder,
           "folder with one sub-folder (images/ + timestamps.txt) per plant");
  set.Path("rig", &rig_path, PathRole::kInputFile, "rig.yml shared by the population");
  set.Path("model", &model_path, PathRole::kInputFile, "SegNet model for the 2D panicle masks");
  set.Text("panicle_masks_subdir", &panicle_masks_subdir,
           "ready-made masks in each plant folder (e.g. masks/panicle) instead of `model`");
  set.Path("out", &out_dir, PathRole::kOutput, "batch output folder: <plant>/, summary.csv, summary.json, logs/")
      .NoEffectOnOutput();
  set.Int("jobs", &jobs, "plants computed at once").Range(1, 256).NoEffectOnOutput();
  set.Text("only_plant", &only_plant, "just this plant (what each Slurm array task runs)");
}

void BatchOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (plants_root.empty()) ThrowOptionError("plants", "give the folder whose sub-folders are the plants");
  if (out_dir.empty()) ThrowOptionError("out", "give the batch output folder");
  if (fs::absolute(out_dir).lexically_normal() == fs::absolute(plants_root).lexically_normal()) {
    ThrowOptionError("out", "{}: must not be the plants folder; choose another folder", out_dir.string());
  }
  if (rig_path.empty()) ThrowOptionError("rig", "give the rig.yml of the booth");
  if (!fs::is_regular_file(rig_path)) {
    ThrowOptionError("rig", "{}: file not found; give the rig.yml of the booth", rig_path.string());
  }
  if (model_path.empty() == panicle_masks_subdir.empty()) {
    ThrowOptionError("model", "give exactly one of `model` model.pt or `panicle_masks_subdir` REL (masks in each "
                              "plant folder)");
  }
  if (!model_path.empty() && !fs::is_regular_file(model_path)) {
    ThrowOptionError("model", "{}: file not found; give a model trained by `panicle3d train`", model_path.string());
  }
  if (executable.empty() || ::access(executable.c_str(), X_OK) != 0) {
    ThrowInputError("panicle3d binary {} is not executable", executable.string());
  }
  // Batch sets these for every plant itself.
  const std::vector<std::pair<const char*, bool>> per_plant{{"images", !run.reconstruct.images_dir.empty()},
                                                            {"rig", !run.reconstruct.rig_path.empty()},
                                                            {"model", !run.model_path.empty()},
                                                            {"panicle_masks", !run.panicle_masks_dir.empty()},
                                                            {"out", !run.out_dir.empty()},
                                                            {"overwrite", run.overwrite}};
  for (const auto& [option, given] : per_plant) {
    if (given) ThrowOptionError(option, "batch sets this `run` option itself for every plant; remove it");
  }
  CheckDeclaredRanges(run);
}

void SlurmOptions::Declare(OptionSet& set) {
  set.Text("partition", &partition, "Slurm partition (empty: the cluster's default)");
  set.Int("array_limit", &array_limit, "at most this many array tasks at once (0: no limit)").Min(0);
  set.Int("cpus_per_task", &cpus_per_task, "cores per plant on the cluster").Min(1);
  set.NegatedFlag("no_submit", &submit, "with `slurm`: write the sbatch script only");
}

void SlurmOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (partition.find_first_of(" \t\n'\"") != std::string::npos) {
    ThrowOptionError("partition", "'{}': not a Slurm partition name", partition);
  }
}

void BatchCommandOptions::Declare(OptionSet& set) {
  batch.Declare(set);
  set.Flag("collect", &collect, "only build summary.csv/json from what is in `out` (after Slurm tasks)");
  set.Flag("slurm", &slurm, "submit a Slurm job array (one task per plant) instead of computing here");
  slurm_options.Declare(set);
}

void BatchCommandOptions::Check() const {
  batch.Check();
  if (slurm) slurm_options.Check();
}

}  // namespace panicle3d::batch
