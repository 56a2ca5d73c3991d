// panicle3d batch: the whole method over a population (see batch/batch.h, batch/slurm.h).
#include <unistd.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli_common.h"
#include "option_flags.h"
#include "panicle3d/batch/batch.h"
#include "panicle3d/batch/slurm.h"
#include "panicle3d/core/error.h"

namespace panicle3d::cli {
namespace {

std::filesystem::path SelfExecutable() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) ThrowInternalError("cannot locate the panicle3d binary (/proc/self/exe: {})", ec.message());
  return self;
}

std::string Eta(double seconds) {
  if (seconds < 90) return fmt::format("{:.0f} s", seconds);
  if (seconds < 5400) return fmt::format("{:.0f} min", seconds / 60);
  return fmt::format("{:.1f} h", seconds / 3600);
}

void PrintTable(const batch::BatchResult& r) {
  fmt::print("{:<24} {:<8} {:>9} {:>9} {:>9} {:>9} {:>9}  {}\n", "plant", "status", "SRM", "PM", "height_mm",
             "panicle_cm3", "seconds", "reason");
  for (const batch::PlantRow& row : r.rows) {
    const auto& rep = row.report;
    auto count = [&](const char* key) {
      return rep.is_object() && rep.contains("counts") ? fmt::format("{}", rep["counts"].value(key, 0)) : "-";
    };
    double seconds = 0;
    if (rep.is_object() && rep.contains("stages")) {
      for (const auto& s : rep["stages"]) seconds += s.value("seconds", 0.0);
    }
    const bool traits = rep.is_object() && rep.contains("traits");
    fmt::print("{:<24} {:<8} {:>9} {:>9} {:>9} {:>9} {:>9}  {}\n", row.plant, batch::ToString(row.status), count("SRM"),
               count("PM"), traits ? fmt::format("{:.0f}", rep["traits"].value("height_mm", 0.0)) : "-",
               traits ? fmt::format("{:.1f}", rep["traits"].value("panicle_volume_mm3", 0.0) / 1000) : "-",
               rep.is_object() ? fmt::format("{:.1f}", seconds) : "-", row.reason);
  }
}

// Batch's own options and the `run` options it forwards, so that errors about either
// name their flags.
OptionSet FlagNamesOf(batch::BatchCommandOptions* options) {
  OptionSet names = OptionSet::Declared(options);
  const OptionSet run = OptionSet::Declared(&options->batch.run);
  for (const Option& o : run.options()) {
    if (names.Find(o.name) == nullptr) names.options().push_back(o);
  }
  return names;
}

}  // namespace

void RegisterBatch(CLI::App& app, const GlobalFlags& flags, Action* action) {
  auto command = std::make_shared<batch::BatchCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "batch", "the whole method for every plant folder under --plants: resumable, atomic per plant, summary.csv; "
               "unrecognised options are passed to `run` for each plant");
  cmd->allow_extras();
  cmd->fallthrough(false);  // unknown options are `run` options, not global ones
  auto declared = std::make_shared<DeclaredFlags>(cmd, OptionSet::Declared(command.get()), false);

  cmd->callback([=, &flags]() {
    command->batch.run_arguments = cmd->remaining();
    *action = [=, &flags]() {
      WithFlagErrors(FlagNamesOf(command.get()), [&] {
        ApplyFlags(*declared, command.get(), "batch");
        batch::BatchOptions* options = &command->batch;
        options->executable = SelfExecutable();
        // Parsed by `run`'s own flags first, so that a typo fails the batch at once instead
        // of failing every plant.
        options->run = ParseRunOptions(options->run_arguments);
        command->Check();
        if (command->slurm) {
          const batch::SlurmSubmission s = batch::SubmitSlurmBatch(*options, command->slurm_options);
          if (s.plants.empty()) {
            fmt::print("every plant under {} is complete in {}; nothing to submit\n", options->plants_root.string(),
                       options->out_dir.string());
          } else if (s.job_id.empty()) {
            fmt::print("wrote {} ({} array tasks); submit it with: sbatch {}\n", s.script.string(), s.plants.size(),
                       s.script.string());
          } else {
            fmt::print("submitted job {} ({} array tasks, script {}); when it finishes run the same command with "
                       "--collect instead of --slurm\n",
                       s.job_id, s.plants.size(), s.script.string());
          }
          return;
        }
        if (command->collect) {
          const batch::BatchResult r = batch::CollectBatch(*options);
          batch::WriteSummary(*options, r);
          PrintTable(r);
          fmt::print("{} done, {} failed, {} pending -> {}/summary.csv, {}/report.html\n", r.skipped_complete, r.failed,
                     r.rows.size() - r.skipped_complete - r.failed, options->out_dir.string(),
                     options->out_dir.string());
          return;
        }
        const auto start = std::chrono::steady_clock::now();
        const batch::BatchResult r = batch::RunBatch(
            *options, [&](const batch::PlantRow& row, const batch::BatchResult& so_far, std::size_t total) {
              if (flags.quiet) return;
              const std::size_t finished = so_far.computed + so_far.skipped_complete + so_far.failed;
              const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
              const std::string eta =
                  so_far.computed > 0 && finished < total
                      ? ", ETA " + Eta(elapsed / double(so_far.computed + so_far.failed) * double(total - finished))
                      : "";
              fmt::print(stderr, "plant {} {}{}: {} done, {} failed, {} left{}\n", row.plant,
                         row.status == batch::PlantStatus::kDone && !row.computed_now ? "already complete"
                                                                                      : batch::ToString(row.status),
                         row.reason.empty() ? "" : " (" + row.reason + ")", so_far.computed + so_far.skipped_complete,
                         so_far.failed, total - finished, eta);
            });
        if (!options->only_plant.empty()) {
          if (r.failed > 0) ThrowInputError("plant {} failed: {}", options->only_plant, r.rows.front().reason);
          return;
        }
        PrintTable(r);
        fmt::print("{} computed, {} already complete, {} failed in {:.1f} s -> {}/summary.csv, {}/report.html\n",
                   r.computed, r.skipped_complete, r.failed, r.seconds, options->out_dir.string(),
                   options->out_dir.string());
        if (!r.ignored.empty()) spdlog::warn("not plants (no images): {}", fmt::join(r.ignored, ", "));
        if (r.failed > 0) {
          ThrowInputError("{} of {} plants failed (reasons in {}/summary.csv); fix them and re-run: complete plants "
                          "are skipped",
                          r.failed, r.rows.size(), options->out_dir.string());
        }
      });
    };
  });
}

}  // namespace panicle3d::cli
