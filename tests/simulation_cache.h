#pragma once
// ctest runs every test in its own process, so a fixture that simulates a plant in
// SetUpTestSuite would render it once per test. Simulations are cached on disk instead,
// keyed by their options and by this test binary (its size and modification time), so a
// rebuilt binary never reuses an older simulator's output. Simulate() renames a finished
// folder into place, so concurrent test processes never see a partial cache entry.
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <string>

#include "panicle3d/core/error.h"
#include "panicle3d/simulation/simulator.h"

namespace panicle3d::testing {

inline std::filesystem::path CachedSimulation(simulation::SimulateOptions options, const std::string& name) {
  struct stat exe {};
  ::stat("/proc/self/exe", &exe);
  const std::string key =
      fmt::format("{}-s{}-v{}-{}x{}-t{}-{}-{}-c{}-tv{}-{}-{}", name, options.seed, options.views, options.rig.width,
                  options.rig.height, options.plant.min_tillers, options.plant.max_tillers,
                  simulation::ToString(options.stage), int(options.calibration), int(options.write_truth_voxels),
                  long(exe.st_size), long(exe.st_mtime));
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "panicle3d-test-cache" / key;
  if (std::filesystem::exists(dir / "simulation.json")) return dir;
  std::filesystem::create_directories(dir.parent_path());
  // Entries of older binaries are never read again; drop those more than a day old.
  std::error_code ignored;
  const auto day_ago = std::filesystem::file_time_type::clock::now() - std::chrono::hours(24);
  for (const auto& entry : std::filesystem::directory_iterator(dir.parent_path(), ignored)) {
    if (entry.last_write_time(ignored) < day_ago) std::filesystem::remove_all(entry.path(), ignored);
  }
  options.out_dir = dir;
  try {
    simulation::Simulate(options);
  } catch (const InputError&) {
    // Another test process finished the same simulation first.
    if (!std::filesystem::exists(dir / "simulation.json")) throw;
  }
  return dir;
}

// The small plant the CLI tests share: 8 views of 600x400, 3-4 tillers, no truth voxels.
inline std::filesystem::path SmallCliPlant() {
  simulation::SimulateOptions o;
  o.views = 8;
  o.rig.width = 600;
  o.rig.height = 400;
  o.seed = 5;
  o.plant.min_tillers = 3;
  o.plant.max_tillers = 4;
  o.write_truth_voxels = false;
  return CachedSimulation(o, "provenance");
}

// The tiny plants of the batch and report tests: 12 views of 600x400, 2-4 tillers, no
// truth voxels.
inline std::filesystem::path TinyPlant(int seed) {
  simulation::SimulateOptions o;
  o.views = 12;
  o.rig.width = 600;
  o.rig.height = 400;
  o.seed = std::uint64_t(seed);
  o.plant.min_tillers = 2;
  o.plant.max_tillers = 4;
  o.write_truth_voxels = false;
  return CachedSimulation(o, "batch");
}

}  // namespace panicle3d::testing
