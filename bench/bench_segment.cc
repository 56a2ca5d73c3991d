// 2D panicle segmentation cost on this machine, printed as a table:
//   build/release/bench/bench_segment [--threads N] [--segnet-tiles N] [--plant DIR]
// - FLOPs and parameters of both architectures (computed from the spec, cross-checked
//   against the torch module);
// - inference tiles/s for segnet-lite (batches of 8) and segnet (a few tiles);
// - seconds per 6000x4000 view through the whole `segment` path (decode at the training
//   scale, tile, infer, splice, upsample, write) with no silhouette (every tile inferred:
//   the worst case), and per 90-view plant; with --plant DIR (a simulated plant folder)
//   the real views and silhouettes are used instead;
// - training seconds per tile and per epoch of the shipped model's data set (1733 tiles).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/image_io.h"
#include "panicle3d/core/process_memory.h"
#include "panicle3d/segmentation2d/architecture.h"
#include "panicle3d/segmentation2d/segment.h"
#include "panicle3d/segmentation2d/segnet_model.h"
#include "panicle3d/segmentation2d/train.h"

namespace fs = std::filesystem;
using namespace panicle3d;
using namespace panicle3d::segmentation2d;

namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// A plant-like view: grey-green background with random strokes, so JPEG sizes and decode
// times resemble real views.
cv::Mat SyntheticView(int width, int height) {
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(200, 205, 210));
  cv::RNG rng(1);
  for (int i = 0; i < 400; ++i) {
    cv::line(image, {rng.uniform(0, width), rng.uniform(0, height)}, {rng.uniform(0, width), rng.uniform(0, height)},
             cv::Scalar(rng.uniform(20, 80), rng.uniform(90, 180), rng.uniform(20, 120)), rng.uniform(2, 12));
  }
  return image;
}

double InferenceTilesPerSecond(Architecture architecture, int tiles, int batch) {
  const SegNetModel model = SegNetModel::Create(architecture, 1);
  std::vector<cv::Mat> input;
  const cv::Mat view = SyntheticView(kTileWidth, kTileHeight);
  for (int i = 0; i < batch; ++i) input.push_back(view);
  model.PredictPanicleProbability({view});  // warm-up (allocations, thread pool)
  const auto start = std::chrono::steady_clock::now();
  int done = 0;
  while (done < tiles) {
    model.PredictPanicleProbability(input);
    done += batch;
  }
  return done / Seconds(start);
}

}  // namespace

int main(int argc, char** argv) {
  panicle3d::KeepFreedMemoryForReuse();
  int threads = 2, segnet_tiles = 2;
  fs::path plant;
  CLI::App app{"SegNet / segnet-lite CPU inference speed (tiles/s) and full-resolution cost per view"};
  app.add_option("--threads", threads, "torch intra-op threads")->check(CLI::PositiveNumber);
  app.add_option("--segnet-tiles", segnet_tiles, "tiles timed for the full SegNet (slow)")->check(CLI::PositiveNumber);
  app.add_option("--plant", plant, "a simulated plant folder")->check(CLI::ExistingDirectory);
  CLI11_PARSE(app, argc, argv);
  SegNetModel::SetThreads(threads);
  const fs::path work = fs::temp_directory_path() / ("panicle3d-bench-segment-" + std::to_string(::getpid()));
  fs::create_directories(work);
  std::printf("bench_segment: %d torch threads, tiles of %dx%d (WxH)\n\n", threads, kTileWidth, kTileHeight);
  std::printf("%-12s %12s %12s %14s\n", "arch", "parameters", "GFLOP/tile", "tiles/s");
  double lite_tiles_per_second = 0;
  for (Architecture a : {Architecture::kSegNetLite, Architecture::kSegNet}) {
    const ArchitectureStats stats = ComputeStats(a);
    const double rate =
        a == Architecture::kSegNet ? InferenceTilesPerSecond(a, segnet_tiles, 1) : InferenceTilesPerSecond(a, 48, 8);
    if (a == Architecture::kSegNetLite) lite_tiles_per_second = rate;
    std::printf("%-12s %12lld %12.2f %14.3f\n", ToString(a).c_str(), static_cast<long long>(stats.parameters),
                stats.flops_per_tile / 1e9, rate);
  }
  std::printf("\nsegnet-lite at full resolution (reduction 1, 153 tiles per 6000x4000 view): %.1f s/view, %.1f "
              "min per 90 views\n",
              153 / lite_tiles_per_second, 90 * 153 / lite_tiles_per_second / 60);

  // Whole segment path on 6000x4000 views at the shipped model's training scale (1500x1000).
  SegmentOptions options;
  options.model_path = work / "lite.pt";
  {
    SegNetModel model = SegNetModel::Create(Architecture::kSegNetLite, 1);
    model.set_training_image_size({1500, 1000});
    model.Save(options.model_path);
  }
  options.threads = threads;
  options.out_dir = work / "out";
  int views = 2;
  if (plant.empty()) {
    options.compute_silhouettes = false;  // every tile: the worst case
    options.images_dir = work / "images";
    fs::create_directories(options.images_dir);
    const cv::Mat view = SyntheticView(6000, 4000);
    for (int v = 0; v < views; ++v) WriteImage(options.images_dir / ("view_" + std::to_string(v) + ".jpg"), view);
  } else {
    options.images_dir = plant / "images";
    options.silhouettes_dir = plant / "masks/silhouette";
  }
  const SegmentResult r = Segment(options);
  views = r.images;
  std::printf("\nsegment %s: %d views at 1/%d, %d of %d tiles inferred\n",
              plant.empty() ? "synthetic 6000x4000 JPEG views, no silhouettes (every tile)" : plant.c_str(), views,
              r.reduction, r.tiles_inferred, r.tiles_total);
  std::printf("  per view: decode %.2f s, infer %.2f s, write %.2f s, total %.2f s -> %.1f min per 90 views\n",
              r.seconds_decode / views, r.seconds_infer / views, r.seconds_write / views, r.seconds_total / views,
              90 * r.seconds_total / views / 60);

  // Training cost: one epoch over 16 tiles of toy data, batch 4.
  {
    const fs::path set = work / "train";
    fs::create_directories(set / "images");
    fs::create_directories(set / "labels");
    for (int i = 0; i < 4; ++i) {  // 720x960 -> 4 tiles each
      const cv::Mat image = SyntheticView(2 * kTileWidth, 2 * kTileHeight);
      cv::Mat label = cv::Mat::zeros(image.size(), CV_8UC1);
      cv::circle(label, {200 + 50 * i, 300}, 80, cv::Scalar(255), cv::FILLED);
      WriteImage(set / "images" / ("t" + std::to_string(i) + ".png"), image);
      WriteMask(set / "labels" / ("t" + std::to_string(i) + ".png"), label);
    }
    for (Architecture a : {Architecture::kSegNetLite}) {
      TrainOptions train;
      train.images_dir = set / "images";
      train.labels_dir = set / "labels";
      train.out_path = work / "trained.pt";
      train.architecture = a;
      train.epochs = 1;
      train.batch_size = 4;
      train.validation_fraction = 0;
      train.threads = threads;
      const TrainResult t = Train(train);
      const double per_tile = t.epochs.back().seconds / t.train_tiles;
      std::printf("\ntrain %s: %.2f s per tile (forward+backward+SGD, batch 4, incl. IoU pass) -> %.0f s per "
                  "epoch of 1733 tiles (the shipped model's training set)\n",
                  ToString(a).c_str(), per_tile, 1733 * per_tile);
    }
  }
  fs::remove_all(work);
  return 0;
}
