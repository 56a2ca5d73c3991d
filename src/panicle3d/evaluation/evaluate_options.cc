// The declared options of `evaluate 2d` and `evaluate 3d` (core/options.h) and their checks.
#include <system_error>

#include "panicle3d/core/error.h"
#include "panicle3d/core/options.h"
#include "panicle3d/evaluation/metrics2d.h"
#include "panicle3d/evaluation/metrics3d.h"

namespace panicle3d::evaluation {

namespace fs = std::filesystem;

void Evaluate2dOptions::Declare(OptionSet& set) {
  set.Path("pred", &pred_dir, PathRole::kInputFolder, "folder of predicted <stem>.png masks");
  set.Path("truth", &truth_dir, PathRole::kInputFolder, "folder of truth masks with the same names");
  set.Path("json", &json_path, PathRole::kOutput, "also write the metrics as JSON to this file").NoEffectOnOutput();
}

void Evaluate2dOptions::Check() const {
  if (pred_dir.empty()) ThrowOptionError("pred", "give the folder of predicted masks");
  if (truth_dir.empty()) ThrowOptionError("truth", "give the folder of truth masks");
  std::error_code ec;
  if (!fs::is_directory(truth_dir, ec)) ThrowOptionError("truth", "{}: folder not found", truth_dir.string());
}

void Evaluate3dOptions::Declare(OptionSet& set) {
  set.Path("srm", &srm_ply, PathRole::kInputFile, "SRM.ply");
  set.Path("pred", &pm_ply, PathRole::kInputFile, "predicted panicle model, PM.ply");
  set.Path("truth", &truth_ply, PathRole::kInputFile, "truth voxels.ply with uchar label (0 plant, 1 panicle)");
  set.Path("json", &json_path, PathRole::kOutput, "also write the metrics as JSON").NoEffectOnOutput();
  grid.Declare(set);
}

void Evaluate3dOptions::Check() const {
  CheckDeclaredRanges(*this);
  if (srm_ply.empty()) ThrowOptionError("srm", "give the SRM.ply");
  if (pm_ply.empty()) ThrowOptionError("pred", "give the predicted panicle model PM.ply");
  if (truth_ply.empty()) ThrowOptionError("truth", "give the truth voxels.ply");
  grid.CheckDeclared();
}

}  // namespace panicle3d::evaluation
