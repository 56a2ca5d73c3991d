#include "panicle3d/calibration/overlay.h"

#include <atomic>

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>

#include "panicle3d/calibration/board_pose.h"
#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/core/staging_directory.h"
#include "panicle3d/core/view_source.h"

namespace panicle3d::calibration {

CheckResult CheckCalibration(const CheckOptions& options, const ProgressCallback& progress) {
  options.Check();
  const Rig rig = ReadRigYaml(options.rig_yml);
  ViewSourceOptions source;
  source.timestamps = options.timestamps;
  const std::vector<PosedView> posed = ResolveViews(options.images_dir, source, rig);
  std::vector<std::filesystem::path> paths;
  for (const auto& v : posed) paths.push_back(v.image_path);
  const std::vector<DetectedBoard> boards = DetectChessboards(paths, options.pattern, progress);
  RequireSameImageSize(boards);
  if (boards.front().image_size != cv::Size(rig.camera.width, rig.camera.height)) {
    ThrowInputError("{} is {}x{} but {} is for {}x{} images", boards.front().path.string(),
                    boards.front().image_size.width, boards.front().image_size.height, options.rig_yml.string(),
                    rig.camera.width, rig.camera.height);
  }
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<double> thetas;
  for (std::size_t i = 0; i < boards.size(); ++i) {
    if (!boards[i].found) continue;
    corners.push_back(boards[i].corners);
    thetas.push_back(posed[i].theta_deg);
  }
  if (corners.empty()) {
    ThrowInputError("{}: no image shows a {} chessboard; check `pattern`", options.images_dir.string(),
                    options.pattern.ToString());
  }
  OutputFolder out(options.out_dir, {options.images_dir});
  const Eigen::Isometry3d plant_from_board = FitBoardOnTurntable(rig, options.pattern, corners, thetas);
  const ReprojectionStats stats = TurntableReprojection(rig, options.pattern, corners, thetas, plant_from_board);

  CheckResult result;
  result.rms_px = stats.rms_px;
  result.max_px = stats.max_px;
  result.views.resize(boards.size());
  std::vector<int> used_index(boards.size(), -1);
  for (std::size_t i = 0, j = 0; i < boards.size(); ++i) {
    if (boards[i].found) used_index[i] = int(j++);
  }
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(std::size_t(0), boards.size(), [&](std::size_t i) {
    CheckView& view = result.views[i];
    view.file_name = boards[i].file_name;
    view.theta_deg = posed[i].theta_deg;
    view.found = boards[i].found;
    const Eigen::Isometry3d camera_from_board = rig.CameraFromPlant(posed[i].theta_deg) * plant_from_board;
    const std::vector<Eigen::Vector2d> predicted = ProjectCorners(rig.camera, options.pattern, camera_from_board);
    cv::Mat image = ReadImage(boards[i].path);
    const int size = std::max(3, image.cols / 300);
    if (view.found) {
      view.rms_px = stats.per_view_rms_px[used_index[i]];
      view.max_px = 0;
      for (std::size_t k = 0; k < predicted.size(); ++k) {
        const cv::Point2f d = boards[i].corners[k];
        view.max_px = std::max(view.max_px, std::hypot(predicted[k].x() - d.x, predicted[k].y() - d.y));
        cv::circle(image, d, size, cv::Scalar(0, 220, 0), 1, cv::LINE_AA);
      }
    }
    for (const auto& p : predicted) {
      const cv::Point2f c(float(p.x()), float(p.y()));
      cv::line(image, c - cv::Point2f(float(size), 0), c + cv::Point2f(float(size), 0), cv::Scalar(0, 0, 255), 1,
               cv::LINE_AA);
      cv::line(image, c - cv::Point2f(0, float(size)), c + cv::Point2f(0, float(size)), cv::Scalar(0, 0, 255), 1,
               cv::LINE_AA);
    }
    const std::string label = view.found ? fmt::format("{}  theta {:.2f} deg  rms {:.3f} px  max {:.3f} px",
                                                       view.file_name, view.theta_deg, view.rms_px, view.max_px)
                                         : fmt::format("{}  theta {:.2f} deg  board not detected (prediction only)",
                                                       view.file_name, view.theta_deg);
    const double scale = std::max(0.4, image.cols / 1500.0);
    cv::putText(image, label, cv::Point(10, int(30 * scale)), cv::FONT_HERSHEY_SIMPLEX, 0.8 * scale,
                cv::Scalar(0, 255, 255), std::max(1, int(2 * scale)), cv::LINE_AA);
    view.overlay = out.Track(boards[i].path.stem().string() + "_check.jpg");
    WriteImage(view.overlay, image, 90);
    ReportProgress(progress, "overlays", ++done, boards.size());
  });
  out.Commit();
  return result;
}

}  // namespace panicle3d::calibration
