#pragma once
// `panicle3d batch --slurm`: the population as a Slurm job array, one array task per
// plant. Each task runs this same batch for its one plant (`--only-plant`), so the
// atomic, resumable and locking rules are identical to a local batch; `batch --collect`
// then builds the summary from what the tasks left in OUT.
#include <filesystem>
#include <string>
#include <vector>

#include "panicle3d/batch/batch.h"

namespace panicle3d::batch {

struct SlurmOptions {
  std::string partition;  // empty = the cluster's default
  int array_limit = 0;    // at most this many tasks at once; 0 = no limit
  int cpus_per_task = 2;  // cores each plant gets
  bool submit = true;     // false: only write the script

  void Declare(OptionSet& set);  // partition, array_limit, cpus_per_task, no_submit
  void Check() const;
};

// `panicle3d batch`: the population and how it is worked through: here (RunBatch), by
// collecting what Slurm tasks left in the output (CollectBatch), or as a Slurm job array
// (SubmitSlurmBatch; it wins over collect).
struct BatchCommandOptions {
  BatchOptions batch;
  bool collect = false;
  bool slurm = false;
  SlurmOptions slurm_options;

  void Declare(OptionSet& set);
  void Check() const;
};

struct SlurmSubmission {
  std::filesystem::path script;     // OUT/slurm/batch.sbatch
  std::vector<std::string> plants;  // array task i = plants[i]
  std::string job_id;               // from sbatch --parsable; empty when not submitted
};

// Plants already complete (manifest matches) are left out of the array.
SlurmSubmission SubmitSlurmBatch(const BatchOptions& options, const SlurmOptions& slurm);

// Single-quoted for POSIX sh.
std::string ShellQuote(const std::string& word);

}  // namespace panicle3d::batch
