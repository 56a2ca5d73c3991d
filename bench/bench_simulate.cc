// Simulator cost: plant generation, BVH build, one rendered view at test and paper
// resolution, and truth voxelisation on the paper's grid.
//   build/release/bench/bench_simulate --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include "panicle3d/simulation/bvh.h"
#include "panicle3d/simulation/plant_generator.h"
#include "panicle3d/simulation/renderer.h"
#include "panicle3d/simulation/simulated_rig.h"
#include "panicle3d/simulation/truth_voxels.h"

namespace panicle3d::simulation {
namespace {

PlantModel BenchPlant() {
  PlantOptions options;
  options.seed = 3;
  options.min_tillers = options.max_tillers = 30;
  return GeneratePlant(options);
}

void BM_GeneratePlantAndBvh(benchmark::State& state) {
  for (auto _ : state) {
    const PlantModel plant = BenchPlant();
    const Bvh bvh(plant.primitives);
    benchmark::DoNotOptimize(bvh.SceneBounds());
  }
}
BENCHMARK(BM_GeneratePlantAndBvh)->Unit(benchmark::kMillisecond);

void BM_RenderView(benchmark::State& state) {
  const PlantModel plant = BenchPlant();
  const Bvh bvh(plant.primitives);
  SimulatedRigOptions rig_options;
  rig_options.width = int(state.range(0));
  rig_options.height = int(state.range(0)) * 2 / 3;
  const Rig rig = MakeSimulatedRig(rig_options);
  std::uint64_t view = 0;
  for (auto _ : state) {
    const RenderedView out = RenderView(plant.primitives, bvh, rig, 4.0 * double(view), {}, view);
    ++view;
    benchmark::DoNotOptimize(out.image_bgr.data);
  }
  state.counters["Mpx/s"] = benchmark::Counter(double(rig_options.width) * rig_options.height * 1e-6,
                                               benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RenderView)->Arg(1200)->Arg(6000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TruthVoxels(benchmark::State& state) {
  const PlantModel plant = BenchPlant();
  for (auto _ : state) {
    const TruthVoxels truth = VoxelizePlant(plant.primitives, VoxelGrid());
    state.counters["voxels"] = double(truth.indices.size());
  }
}
BENCHMARK(BM_TruthVoxels)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace panicle3d::simulation

BENCHMARK_MAIN();
