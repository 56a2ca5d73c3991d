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

#include "panicle3d/core/image_io.h"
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
  // Without a silhouettes folder, each view's silhouette is computed at full size with
  // `silhouette` (and `background`, the empty-booth photo its background method needs),
  // as `run` computes the silhouettes it votes with: tiles outside it are skipped and the
  // mask is kept inside it, so the booth is never panicle. false keeps the net's raw
  // output everywhere (`no_silhouettes`).
  bool compute_silhouettes = true;
  silhouette::SilhouetteOptions silhouette;
  std::filesystem::path background;
  // Without a silhouettes folder and with compute_silhouettes false: when set, tiles are skipped where this colour rule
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
  // Views whose JPEG data libjpeg reports as corrupt are refused; true uses them as
  // decoded, with a warning each (SegmentResult::warnings).
  bool allow_corrupt_images = false;
  // Also return the masks written (SegmentResult::masks), so a caller that votes with them
  // need not decode the PNGs again (`run` votes with up to 90 masks of 24 MP).
  bool keep_masks = false;

  // model, images, out, silhouettes, the silhouette options and the inference settings;
  // image_paths, skip_by_colour and keep_masks are how `run` calls it.
  void Declare(OptionSet& set);
  void Check() const;
  void CheckSilhouettes() const;  // the silhouette options, folder and background photo
};

struct SegmentResult {
  int images = 0;
  int reduction = 1;
  int tiles_total = 0, tiles_inferred = 0;  // tiles_total - tiles_inferred were skipped as background
  double seconds_decode = 0, seconds_infer = 0, seconds_write = 0, seconds_total = 0;
  // With keep_masks: (image stem, the mask written for it: CV_8UC1 0/255 at the image's
  // full size), in the order of the image files.
  std::vector<std::pair<std::string, cv::Mat>> masks;
  std::vector<std::string> warnings;  // with allow_corrupt_images: the corrupt views used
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

// The silhouette Segment keeps a view's mask inside, at the views' full size: the
// silhouettes folder's, else computed from the image (compute_silhouettes), else empty.
// `background`: what ReadSegmentBackground returns.
// `accept_corrupt` as for ReadImage; `full_image`: the view already decoded at full size,
// if the caller has it (else it is decoded here).
cv::Mat ViewSilhouette(const std::filesystem::path& image, const SegmentOptions& options, const cv::Size& full_size,
                       const cv::Mat& background, CorruptImageLog* accept_corrupt = nullptr,
                       const cv::Mat& full_image = {});
// The empty-booth photo when the silhouettes are computed with it (else empty); throws
// InputError unless it has the views' full size.
cv::Mat ReadSegmentBackground(const SegmentOptions& options, const cv::Size& full_size);

// The reduction in {1, 2, 4, 8} whose reduced width is nearest (in ratio) to training_width.
int MatchingReduction(int image_width, int training_width);

}  // namespace panicle3d::segmentation2d
