#include "panicle3d/batch/slurm.h"

#include <sys/wait.h>

#include <cstdio>

#include <fmt/format.h>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"

namespace panicle3d::batch {
namespace fs = std::filesystem;

std::string ShellQuote(const std::string& word) {
  std::string quoted = "'";
  for (const char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

SlurmSubmission SubmitSlurmBatch(const BatchOptions& options, const SlurmOptions& slurm) {
  options.Check();
  slurm.Check();
  SlurmSubmission submission;
  for (const PlantRow& row : CollectBatch(options).rows) {
    if (row.status != PlantStatus::kDone) submission.plants.push_back(row.plant);
  }
  if (submission.plants.empty()) return submission;
  const fs::path out = fs::absolute(options.out_dir);
  EnsureWritableDirectory(out / "slurm", "`out`");
  fs::create_directories(out / "logs");

  std::string task =
      fmt::format("exec {} -q batch --plants {} --rig {} --out {}", ShellQuote(fs::absolute(options.executable)),
                  ShellQuote(fs::absolute(options.plants_root)), ShellQuote(fs::absolute(options.rig_path)),
                  ShellQuote(out));
  if (!options.model_path.empty()) task += " --model " + ShellQuote(fs::absolute(options.model_path));
  if (!options.panicle_masks_subdir.empty())
    task += " --panicle-masks-subdir " + ShellQuote(options.panicle_masks_subdir);
  task += " --only-plant \"${plants[$SLURM_ARRAY_TASK_ID]}\"";
  for (const std::string& a : options.run_arguments) task += " " + ShellQuote(a);

  std::string script = "#!/bin/bash\n# Written by panicle3d batch --slurm: one array task per plant.\n";
  script += "#SBATCH --job-name=panicle3d-batch\n";
  script += fmt::format("#SBATCH --array=0-{}{}\n", submission.plants.size() - 1,
                        slurm.array_limit > 0 ? fmt::format("%{}", slurm.array_limit) : "");
  script += fmt::format("#SBATCH --cpus-per-task={}\n", slurm.cpus_per_task);
  script += fmt::format("#SBATCH --output={}/logs/slurm-%A_%a.out\n", out.string());
  if (!slurm.partition.empty()) script += fmt::format("#SBATCH --partition={}\n", slurm.partition);
  script += "set -euo pipefail\nplants=(";
  for (const std::string& p : submission.plants) script += " " + ShellQuote(p);
  script += " )\n" + task + "\n";
  submission.script = out / "slurm" / "batch.sbatch";
  WriteBytesAtomically(submission.script, script);
  fs::permissions(submission.script, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  if (!slurm.submit) return submission;

  const std::string command = "sbatch --parsable " + ShellQuote(submission.script.string()) + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) ThrowInputError("cannot run sbatch; is Slurm installed? ({} was written)", submission.script.string());
  std::string output;
  char buffer[256];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = ::pclose(pipe);
  while (!output.empty() && (output.back() == '\n' || output.back() == '\r')) output.pop_back();
  if (status != 0 || output.empty()) {
    const auto newline = output.find('\n');
    ThrowInputError("sbatch failed ({}); the script is {}; submit it by hand or check the cluster",
                    output.substr(0, newline), submission.script.string());
  }
  submission.job_id = output.substr(0, output.find(';'));
  return submission;
}

}  // namespace panicle3d::batch
