#pragma once
// Shape from silhouette (paper section 2.6): a voxel survives iff its centre projects
// into the silhouette in every view where it is inside the image (or, with
// outside_image_carves, in every view). CarveHierarchical gets the same answer as the
// brute-force CarveDense while touching mostly the cells near the visual hull's surface:
// a cell's voxel-centre box is projected (8 corners -> padded pixel rectangle; with AVX2
// in single precision, widened by its rounding bound) and
// decided whole by an integral image when the rectangle is all background (carved) or
// all silhouette (that view is done for the cell); only straddling cells recurse, taking
// their straddling views emptiest first. Leaf cells test their live voxels view by view
// (testing the leaf as a whole only while many voxels live), eight or sixteen at a time
// (AVX2, AVX-512): in single precision where that provably gives the double-precision
// pixel, else exactly.
#include <cstdint>
#include <vector>

#include "panicle3d/carving/carving_view.h"
#include "panicle3d/carving/occupancy.h"
#include "panicle3d/core/progress.h"
#include "panicle3d/core/voxel_grid.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::carving {

// The voxel tests the hierarchical carver's leaves can run.
enum class VoxelTestKernel {
  kScalar,  // the exact double-precision test CarveDense runs, one voxel at a time
  kAvx2,    // eight voxels at a time (AVX2 + FMA), single precision where provably exact
  kAvx512,  // the same sixteen at a time (AVX-512 F + DQ)
};
bool VoxelTestKernelAvailable(VoxelTestKernel kernel);  // on this CPU (kScalar: always)
VoxelTestKernel FastestVoxelTestKernel();               // on this CPU
const char* VoxelTestKernelName(VoxelTestKernel kernel);

struct SfsOptions {
  VoxelGrid grid;                     // default (docs/formats.md#voxel-grid): 1024 x 1024 x 1000 of 1 mm
  bool outside_image_carves = false;  // default false: a view only carves what it sees
  // Side of the top-level cells (the parallel tasks), halved down to leaves: cells at most
  // leaf_cell_voxels a side test their voxels one by one. 48/12 was among the fastest sizes
  // measured at paper scale (docs/benchmarks.md#cell-sizes).
  int top_cell_voxels = 48;
  int leaf_cell_voxels = 12;
  // Padding of a projected cell rectangle, on each side: pad_px plus pad_fraction of the
  // rectangle's larger side. The corners of a box bound its pinhole projection exactly;
  // the padding covers the bending of the box edges by lens distortion (tests check it
  // is conservative with 10x the simulated rig's distortion).
  double pad_px = 0.5;
  double pad_fraction = 0.02;
  // The leaves' voxel test (same answer bit for bit with every kernel): by default the
  // widest this CPU has, as a wider kernel tests more voxels per instruction and was the
  // fastest where measured (docs/benchmarks.md#sfs-and-ssrm; not measured on CPUs that
  // slow their clock for AVX-512). kScalar also projects the cells' corners in double
  // precision.
  VoxelTestKernel voxel_test = FastestVoxelTestKernel();
  // Stop with InputError when more voxels than this survive (0 = no limit); callers
  // derive it from the memory they may use.
  std::uint64_t max_voxels = 0;

  // The grid, outside_image_carves, the cell sizes, the padding and the voxel test
  // (max_voxels is the caller's, derived from its memory budget).
  void Declare(OptionSet& set);
  void Check() const;
};

// Order views so that each next view is as far as possible (in viewing direction) from
// those before it: a cell carved by any view is usually carved by an early one.
std::vector<int> CarvingOrder(const std::vector<CarvingView>& views);

// Hierarchical carving, parallel over top-level cells (TBB), deterministic.
Occupancy CarveHierarchical(const std::vector<CarvingView>& views, const SfsOptions& options,
                            const ProgressCallback& progress = {});

// Reference: every voxel of slices k in [k_begin, k_end) (k_end < 0: to the top) tested
// against every view. The benchmark times a block of slices and extrapolates.
Occupancy CarveDense(const std::vector<CarvingView>& views, const SfsOptions& options, int k_begin = 0, int k_end = -1);

}  // namespace panicle3d::carving
