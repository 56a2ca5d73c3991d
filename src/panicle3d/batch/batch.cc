#include "panicle3d/batch/batch.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <fstream>
#include <map>
#include <thread>

#include <fmt/format.h>

#include "panicle3d/batch/child_process.h"
#include "panicle3d/batch/manifest.h"
#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/interrupt.h"
#include "panicle3d/core/json_text.h"
#include "panicle3d/core/options.h"

namespace panicle3d::batch {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

// An exclusive advisory lock on OUT/.locks/<plant>.lock. Its descriptor is handed to the
// plant's child (and to no other child), so the lock lasts until both the batch and that
// child are gone.
class PlantLock {
 public:
  PlantLock(const fs::path& out_dir, const std::string& plant) {
    const fs::path dir = out_dir / ".locks";
    fs::create_directories(dir);
    const fs::path path = dir / (plant + ".lock");
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) ThrowInputError("{}: cannot create the lock file; check that `out` is writable", path.string());
  }
  ~PlantLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  PlantLock(const PlantLock&) = delete;
  PlantLock& operator=(const PlantLock&) = delete;
  bool TryLock() { return ::flock(fd_, LOCK_EX | LOCK_NB) == 0; }
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
};

fs::path PlantOut(const BatchOptions& o, const std::string& plant) { return o.out_dir / plant; }
fs::path PartialOut(const BatchOptions& o, const std::string& plant) { return o.out_dir / (plant + ".partial"); }
fs::path FailedRecord(const BatchOptions& o, const std::string& plant) { return o.out_dir / (plant + ".failed.json"); }
fs::path LogPath(const BatchOptions& o, const std::string& plant) { return o.out_dir / "logs" / (plant + ".log"); }

// Leftovers of an interrupted attempt: OUT/<plant>.partial, the child's own staging
// folders OUT/<plant>.partial.partial-<pid>, and OUT/<plant>.old-<pid> of a replacement.
void RemoveLeftovers(const BatchOptions& o, const std::string& plant) {
  std::error_code ec;
  for (fs::directory_iterator it(o.out_dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name == plant + ".partial" || name.rfind(plant + ".partial.partial-", 0) == 0 ||
        name.rfind(plant + ".old-", 0) == 0) {
      std::error_code ignored;
      fs::remove_all(it->path(), ignored);
    }
  }
}

nlohmann::json ReadJsonOrNull(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}

std::vector<std::string> ChildArguments(const BatchOptions& o, const PlantInput& plant) {
  // Plants side by side share the cores instead of each starting one thread per core.
  const int threads = std::max(1, int(std::thread::hardware_concurrency()) / o.jobs);
  const pipeline::RunOptions run = PlantRunOptions(o, plant, PartialOut(o, plant.name));
  std::vector<std::string> argv{fs::absolute(o.executable).string(),
                                "-q",
                                "--threads",
                                std::to_string(threads),
                                "run",
                                "--images",
                                run.reconstruct.images_dir.string(),
                                "--rig",
                                run.reconstruct.rig_path.string()};
  if (run.reconstruct.views.timestamps != o.run.reconstruct.views.timestamps) {
    argv.insert(argv.end(), {"--timestamps", run.reconstruct.views.timestamps.string()});
  }
  if (!run.panicle_masks_dir.empty()) {
    argv.insert(argv.end(), {"--panicle-masks", run.panicle_masks_dir.string()});
  } else {
    argv.insert(argv.end(), {"--model", run.model_path.string()});
  }
  argv.insert(argv.end(), o.run_arguments.begin(), o.run_arguments.end());
  argv.insert(argv.end(), {"--out", run.out_dir.string()});
  return argv;
}

void RecordFailure(const BatchOptions& o, PlantRow* row, const std::string& reason) {
  row->status = PlantStatus::kFailed;
  row->reason = reason;
  const nlohmann::json record = {{"plant", row->plant},
                                 {"reason", reason},
                                 {"parameters_hash", row->parameters_hash},
                                 {"log", LogPath(o, row->plant).string()}};
  WriteBytesAtomically(FailedRecord(o, row->plant), JsonText(record));
}

// The child succeeded: seal OUT/<plant>.partial with its manifest and move it into place.
void Publish(const BatchOptions& o, const nlohmann::json& manifest, PlantRow* row) {
  const fs::path partial = PartialOut(o, row->plant), final_dir = PlantOut(o, row->plant);
  WriteBytesAtomically(partial / "manifest.json", JsonText(manifest));
  std::error_code ec;
  fs::path old;
  if (fs::exists(final_dir)) {
    old = o.out_dir / (row->plant + ".old-" + std::to_string(::getpid()));
    fs::rename(final_dir, old, ec);
    if (ec) ThrowInputError("{}: cannot replace it ({})", final_dir.string(), ec.message());
  }
  fs::rename(partial, final_dir, ec);
  if (ec) ThrowInternalError("cannot move {} to {}: {}", partial.string(), final_dir.string(), ec.message());
  if (!old.empty()) fs::remove_all(old, ec);
  fs::remove(FailedRecord(o, row->plant), ec);
  row->status = PlantStatus::kDone;
  row->report = ReadJsonOrNull(final_dir / "report.json");
}

// True (and the row filled as done) when OUT/<plant>/ holds the outputs of exactly these
// inputs and parameters.
bool FoundComplete(const BatchOptions& o, const std::string& plant, const nlohmann::json& manifest, PlantRow* row) {
  const nlohmann::json stored = ReadJsonOrNull(PlantOut(o, plant) / "manifest.json");
  if (!stored.is_object() || stored.value("parameters_hash", "") != manifest.at("parameters_hash")) return false;
  row->status = PlantStatus::kDone;
  row->report = ReadJsonOrNull(PlantOut(o, plant) / "report.json");
  return true;
}

std::string DescribeFailedChild(const ChildExit& exit, const fs::path& log) {
  const std::string line = LastErrorLine(log);
  if (exit.signal != 0) {
    return fmt::format("killed by signal {} ({}){}", exit.signal, strsignal(exit.signal),
                       line.empty() ? "" : ": " + line);
  }
  if (!line.empty()) return line;
  return fmt::format("panicle3d run exited with code {}; see {}", exit.exit_code, log.string());
}

std::vector<PlantInput> SelectPlants(const BatchOptions& o, Population* population) {
  if (o.only_plant.empty()) return population->plants;
  for (const PlantInput& p : population->plants) {
    if (p.name == o.only_plant) return {p};
  }
  ThrowOptionError("only_plant", "{}: no such plant with images under {}", o.only_plant, o.plants_root.string());
}

}  // namespace

std::string ToString(PlantStatus status) {
  switch (status) {
    case PlantStatus::kDone: return "done";
    case PlantStatus::kFailed: return "failed";
    case PlantStatus::kPending: return "pending";
  }
  return "pending";
}

namespace {

// The plants of one invocation: a queue of plants to start, the children running, and
// the rows as plants finish. Each step below is one thing the batch loop does.
class Scheduler {
 public:
  Scheduler(const BatchOptions& options, std::vector<PlantInput> plants, const PlantCallback& on_plant,
            BatchResult* result)
      : o_(options), plants_(std::move(plants)), on_plant_(on_plant), result_(result) {
    result_->rows.resize(plants_.size());
    for (std::size_t i = 0; i < plants_.size(); ++i) {
      result_->rows[i].plant = plants_[i].name;
      queue_.push_back(i);
    }
  }

  bool Busy() const { return !queue_.empty() || !running_.empty(); }

  // Ctrl-C / SIGTERM: start nothing more, pass the signal on to the plants running (a
  // terminal's Ctrl-C reached them already), wait for them and keep none of their work;
  // completed plants stay published and a rerun resumes.
  void StopOnInterrupt() {
    const int signal_number = InterruptSignal();
    if (signal_number == 0) return;
    for (const auto& [pid, plant] : running_) ::kill(pid, signal_number);
    for (auto& [pid, plant] : running_) {
      ::waitpid(pid, nullptr, 0);
      RemoveLeftovers(o_, plants_[plant.plant].name);
    }
    running_.clear();
    ThrowIfInterrupted();
  }

  // Starts queued plants up to --jobs, skipping those found complete; false when every
  // queued plant was locked by another batch (nothing could be started or skipped).
  bool StartPlants() {
    bool progressed = false;
    for (std::size_t n = queue_.size(); n > 0 && int(running_.size()) < o_.jobs; --n) {
      const std::size_t i = queue_.front();
      queue_.pop_front();
      auto lock = std::make_unique<PlantLock>(o_.out_dir, plants_[i].name);
      if (!lock->TryLock()) {  // another batch or Slurm task is on it: come back later
        queue_.push_back(i);
        continue;
      }
      progressed = true;
      StartPlant(i, std::move(lock));
    }
    return progressed;
  }

  // Waits for one child and publishes or records its plant.
  void FinishOneChild() {
    const ChildExit exit = WaitForAnyChild();
    if (exit.pid < 0) return;  // interrupted: StopOnInterrupt stops the batch
    auto it = running_.find(exit.pid);
    if (it == running_.end()) return;  // not one of ours
    if (InterruptSignal() != 0) {      // stopped by the same Ctrl-C: not a failure of the plant
      RemoveLeftovers(o_, plants_[it->second.plant].name);
      running_.erase(it);
      return;
    }
    const std::size_t i = it->second.plant;
    PlantRow& row = result_->rows[i];
    const std::string& name = plants_[i].name;
    row.computed_now = true;
    try {
      if (exit.signal == 0 && exit.exit_code == 0 && fs::exists(PartialOut(o_, name) / "report.json")) {
        Publish(o_, it->second.manifest, &row);
      } else {
        RemoveLeftovers(o_, name);
        RecordFailure(o_, &row, DescribeFailedChild(exit, LogPath(o_, name)));
      }
    } catch (const InputError& e) {
      RecordFailure(o_, &row, e.what());
    }
    running_.erase(it);  // releases the plant's lock
    Finished(i);
  }

  bool Running() const { return !running_.empty(); }

 private:
  struct Child {
    std::size_t plant;
    std::unique_ptr<PlantLock> lock;
    nlohmann::json manifest;
  };

  void StartPlant(std::size_t i, std::unique_ptr<PlantLock> lock) {
    const PlantInput& plant = plants_[i];
    PlantRow& row = result_->rows[i];
    RemoveLeftovers(o_, plant.name);
    try {
      nlohmann::json manifest = BuildManifest(o_, plant);
      row.parameters_hash = manifest.at("parameters_hash");
      if (FoundComplete(o_, plant.name, manifest, &row)) {
        Finished(i);
        return;
      }
      const pid_t pid = StartChild(ChildArguments(o_, plant), LogPath(o_, plant.name), lock->fd());
      running_.emplace(pid, Child{i, std::move(lock), std::move(manifest)});
    } catch (const InputError& e) {
      RecordFailure(o_, &row, e.what());
      Finished(i);
    }
  }

  void Finished(std::size_t i) {
    const PlantRow& row = result_->rows[i];
    if (row.status == PlantStatus::kFailed) ++result_->failed;
    if (row.status == PlantStatus::kDone) (row.computed_now ? result_->computed : result_->skipped_complete)++;
    if (on_plant_) on_plant_(row, *result_, plants_.size());
  }

  const BatchOptions& o_;
  const std::vector<PlantInput> plants_;
  const PlantCallback& on_plant_;
  BatchResult* result_;
  std::map<pid_t, Child> running_;
  std::deque<std::size_t> queue_;
};

}  // namespace

BatchResult RunBatch(const BatchOptions& options, const PlantCallback& on_plant) {
  options.Check();
  const auto start = Clock::now();
  Population population = DiscoverPlants(options.plants_root, options.panicle_masks_subdir);
  std::vector<PlantInput> plants = SelectPlants(options, &population);
  EnsureWritableDirectory(options.out_dir, "`out`");
  fs::create_directories(options.out_dir / "logs");
  BatchResult result;
  result.ignored = population.ignored;
  Scheduler scheduler(options, std::move(plants), on_plant, &result);
  while (scheduler.Busy()) {
    scheduler.StopOnInterrupt();
    const bool progressed = scheduler.StartPlants();
    if (scheduler.Running()) {
      scheduler.FinishOneChild();
    } else if (!progressed && scheduler.Busy()) {
      // Every remaining plant is locked by another batch or Slurm task: wait for it.
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
  }
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (options.only_plant.empty()) WriteSummary(options, result);
  return result;
}

BatchResult CollectBatch(const BatchOptions& options) {
  Population population = DiscoverPlants(options.plants_root, options.panicle_masks_subdir);
  BatchResult result;
  result.ignored = population.ignored;
  for (const PlantInput& plant : population.plants) {
    PlantRow row;
    row.plant = plant.name;
    try {
      const nlohmann::json manifest = BuildManifest(options, plant);
      row.parameters_hash = manifest.at("parameters_hash");
      if (FoundComplete(options, plant.name, manifest, &row)) {
        ++result.skipped_complete;
      } else if (const nlohmann::json record = ReadJsonOrNull(FailedRecord(options, plant.name)); !record.is_null()) {
        row.status = PlantStatus::kFailed;
        row.reason = record.value("reason", std::string("unknown"));
        ++result.failed;
      }
    } catch (const InputError& e) {
      row.status = PlantStatus::kFailed;
      row.reason = e.what();
      ++result.failed;
    }
    result.rows.push_back(std::move(row));
  }
  return result;
}

}  // namespace panicle3d::batch
