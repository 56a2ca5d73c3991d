#pragma once
// `panicle3d batch`: the whole method over a population, one `panicle3d run` child process
// per plant (a crash or out-of-memory in one plant cannot take the batch down, and each
// plant's peak memory is its own).
//
// Nothing is lost and nothing is trusted half-done:
// - a plant is computed into OUT/<plant>.partial/ and renamed to OUT/<plant>/ only when
//   `run` succeeded and its manifest.json (input checksums + parameters hash) is written;
// - a re-run skips a plant whose manifest matches its current inputs and parameters and
//   recomputes it otherwise; leftovers of an interrupted run (*.partial*) are removed;
// - a failing plant is recorded in OUT/<plant>.failed.json with its reason (the child's
//   one-line error) and the batch goes on; a later success removes the record;
// - each plant is locked (OUT/.locks/<plant>.lock) while it is worked on, so Slurm array
//   tasks and local batches sharing OUT never compute one plant twice at once; children
//   die with the batch (PR_SET_PDEATHSIG), so a killed batch leaves no orphan writing.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "panicle3d/batch/plants.h"
#include "panicle3d/pipeline/run.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::batch {

struct BatchOptions {
  std::filesystem::path plants_root;  // ROOT: one sub-folder per plant
  std::filesystem::path out_dir;      // OUT
  std::filesystem::path rig_path;     // rig.yml, shared by the population
  std::filesystem::path model_path;   // model.pt (or per-plant masks, below)
  // REL: each plant's ready-made 2D panicle masks in ROOT/<plant>/REL instead of the
  // model (another segmenter's output, or truth).
  std::string panicle_masks_subdir;
  // Further `panicle3d run` options, forwarded verbatim to every plant's `run`, and the
  // same parsed (`run` below): the manifests hash the options they resolve to, so how an
  // option is spelled, or whether a default is spelled out, does not matter.
  std::vector<std::string> run_arguments;
  // The run options every plant shares; batch sets images, rig, model or masks, the
  // view source when none is given, and out for each plant.
  pipeline::RunOptions run;
  std::filesystem::path executable;  // the panicle3d binary that runs each plant
  int jobs = 1;                      // plants computed at once
  std::string only_plant;            // just this plant (a Slurm array task)

  // plants, rig, model, panicle_masks_subdir, out, jobs and only_plant; the `run` options
  // are `run`'s own, and the executable is the caller's.
  void Declare(OptionSet& set);
  void Check() const;
};

enum class PlantStatus { kDone, kFailed, kPending };
std::string ToString(PlantStatus status);

struct PlantRow {
  std::string plant;
  PlantStatus status = PlantStatus::kPending;
  std::string reason;         // failed: the child's error line
  bool computed_now = false;  // done by this invocation (not found complete)
  nlohmann::json report;      // OUT/<plant>/report.json when done
  std::string parameters_hash;
};

struct BatchResult {
  std::vector<PlantRow> rows;        // one per plant, population order
  std::vector<std::string> ignored;  // sub-folders without images
  std::size_t computed = 0, skipped_complete = 0, failed = 0;
  double seconds = 0;
};

// Called after each plant finishes (computed, found complete, or failed) with its row,
// the tallies so far and the number of plants in this invocation.
using PlantCallback = std::function<void(const PlantRow& row, const BatchResult& so_far, std::size_t total)>;

BatchResult RunBatch(const BatchOptions& options, const PlantCallback& on_plant = {});

// The population's state on disk, without computing anything (`batch --collect`, and the
// end of every batch): done = OUT/<plant>/ with a manifest matching its current inputs.
BatchResult CollectBatch(const BatchOptions& options);

// OUT/summary.csv, OUT/summary.json, OUT/panicles.csv and OUT/report.html (the batch's
// page, report/batch_report.h), each written atomically.
void WriteSummary(const BatchOptions& options, const BatchResult& result);

}  // namespace panicle3d::batch
