// Options shared by `reconstruct` and `run`: where the views are, how they are posed,
// how silhouettes are made, and the voxel grid.
#include "cli_common.h"
#include "panicle3d/pipeline/reconstruct.h"

namespace panicle3d::cli {

// Defined in silhouettes_command.cc: the segmentation options both commands share.
void AddSilhouetteOptions(CLI::App* cmd, silhouette::SilhouetteOptions* options, std::string* method,
                          std::filesystem::path* background);

void AddReconstructOptions(CLI::App* cmd, pipeline::ReconstructOptions* options, std::string* method,
                           double* memory_gb) {
  cmd->add_option("--images", options->images_dir, "folder of turntable images")->required();
  cmd->add_option("--rig", options->rig_path, "rig.yml (camera + turntable)")->required();
  cmd->add_option("--timestamps", options->views.timestamps, "timestamps.txt: <file> <ms> per image");
  cmd->add_option("--angles-file", options->views.angles_file, "<file> <theta deg> per image");
  cmd->add_option("--views-evenly", options->views.views_evenly, "N views 360/N apart in file-name order");
  cmd->add_option("--silhouettes", options->silhouettes_dir, "folder of masks <stem>.png (default: computed)");
  cmd->add_option("--decode-reduction", options->decode_reduction,
                  "decode images at 1/R size: 1, 2, 4, 8, or 0 = automatic from the voxel size (default)");
  cmd->add_flag("--outside-image-carves", options->sfs.outside_image_carves,
                "a voxel outside a view's image is carved (default: only views that see it carve)");
  cmd->add_option("--memory-gb", *memory_gb, "memory the stage may use, GiB (default 0: 3/4 of physical memory)")
      ->check(CLI::NonNegativeNumber);
  AddSilhouetteOptions(cmd, &options->segmentation, method, &options->background);
  AddGridOptions(cmd, &options->sfs.grid);
}

nlohmann::json ReconstructParameters(const pipeline::ReconstructOptions& options, const std::string& method) {
  const VoxelGrid& g = options.sfs.grid;
  return {{"images", options.images_dir.string()},
          {"rig", options.rig_path.string()},
          {"silhouettes", options.silhouettes_dir.string()},
          {"method", method},
          {"min_sum", options.segmentation.min_sum},
          {"min_blob_px", options.segmentation.min_blob_px},
          {"decode_reduction", options.decode_reduction},
          {"outside_image_carves", options.sfs.outside_image_carves},
          {"grid_origin_mm", {g.origin_mm.x(), g.origin_mm.y(), g.origin_mm.z()}},
          {"grid_dims", {g.dims.x(), g.dims.y(), g.dims.z()}},
          {"voxel_mm", g.voxel_mm}};
}

}  // namespace panicle3d::cli
