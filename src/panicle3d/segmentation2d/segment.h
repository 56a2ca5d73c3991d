#pragma once
// Panicle masks for a folder of views (paper section 2.3): each image is decoded at the
// model's training scale, padded and cut into tiles; tiles without any silhouette pixel
// are background and skipped; the rest go through the SegNet in batches; the per-tile
// probabilities are spliced, trimmed, scaled back to the image size and thresholded.
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "panicle3d/core/progress.h"
#include "panicle3d/segmentation2d/colour_threshold.h"
#include "panicle3d/silhouette/silhouette.h"

namespace panicle3d {
class OptionSet;
}  // namespace panicle3d

namespace panicle3d::segmentation2d {

struct SegmentOptions {
  std::filesystem::path model_path;  // model written by panicle3d train (required)
  std::filesystem::path images_dir;  // views (required unless image_paths is given)
  // These views instead of every image in images_dir (`run` passes its voting views), so
  // that errors name the user's files.
  std::vector<std::filesystem::path> image_paths;
  std::filesystem::path out_dir;          // writes <out>/<stem>.png per view (created)
  std::filesystem::path silhouettes_dir;  // optional <stem>.png silhouettes: tiles outside are skipped
                                          // and the panicle mask is restricted to the silhouette
  // Without a silhouettes folder: when set, tiles are skipped where this colour rule
  // (eq. 1 or HSV, not the background method) finds no plant pixel in the decoded image.
  // `run` uses it, as its full-size silhouettes are written later by the reconstruction.
  std::optional<silhouette::SilhouetteOptions> skip_by_colour;
  // A pixel is panicle when the net's probability exceeds this. 0.5 is the arg-max of the
  // two classes (SegNet's rule); the training's class weighting shifts the net towards
  // panicle, so a higher value trades 2D recall for precision
  // (docs/benchmarks.md#coarse-rules-and-voting-threshold).
  double panicle_threshold = 0.5;
  int batch_size = 8;  // tiles per forward pass
  int reduction = 0;   // decode at 1/reduction (1, 2, 4, 8); 0 = the one whose width
                       // is nearest the model's training images
  int threads = 0;     // torch CPU threads, 0 = one per core
  // Also return the masks written (SegmentResult::masks), so a caller that votes with them
  // need not decode the PNGs again (`run` votes with up to 90 masks of 24 MP).
  bool keep_masks = false;

  // model, images, out, silhouettes and the inference settings; image_paths,
  // skip_by_colour and keep_masks are how `run` calls it.
  void Declare(OptionSet& set);
  void Check() const;
};

struct SegmentResult {
  int images = 0;
  int reduction = 1;
  int tiles_total = 0, tiles_inferred = 0;  // tiles_total - tiles_inferred were skipped as background
  double seconds_decode = 0, seconds_infer = 0, seconds_write = 0, seconds_total = 0;
  // With keep_masks: (image stem, the mask written for it: CV_8UC1 0/255 at the image's
  // full size), in the order of the image files.
  std::vector<std::pair<std::string, cv::Mat>> masks;
};

// Throws InputError for a bad model, image or silhouette (naming the file).
SegmentResult Segment(const SegmentOptions& options, const ProgressCallback& progress = {});

// `panicle3d segment`: masks from a model, or with colour_baseline from the best single
// colour threshold fitted on labelled images (FitColourThreshold, SegmentByColourThreshold)
// into segment.out_dir.
struct SegmentCommandOptions {
  SegmentOptions segment;
  bool colour_baseline = false;
  ColourThresholdFitOptions fit;

  void Declare(OptionSet& set);
  void Check() const;
};

// The reduction in {1, 2, 4, 8} whose reduced width is nearest (in ratio) to training_width.
int MatchingReduction(int image_width, int training_width);

}  // namespace panicle3d::segmentation2d
