#include "panicle3d/calibration/turntable.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "panicle3d/calibration/board_pose.h"
#include "panicle3d/calibration/least_squares.h"
#include "panicle3d/calibration/turntable_steps.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/core/view_source.h"

namespace panicle3d::calibration {
namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }
constexpr double kDegPerRad = 180.0 / M_PI;

double WrapDeg(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0) a += 360.0;
  return a - 180.0;
}

// A turntable model in a world frame with Z on the axis and the origin on it:
// rig (speed unused), the board pose in the plant frame, the turn angle of each view.
struct TurntableModel {
  Rig rig;
  Eigen::Isometry3d plant_from_board = Eigen::Isometry3d::Identity();
  std::vector<double> thetas_deg;
};

// Signed angle of the relative rotation R_i R_0^T about `axis`.
double SignedAngleAbout(const Eigen::Matrix3d& relative, const Eigen::Vector3d& axis) {
  const Eigen::AngleAxisd aa(relative);
  return aa.angle() * kDegPerRad * (aa.axis().dot(axis) >= 0 ? 1.0 : -1.0);
}

// World frame with +Z = axis (turned to image-up), origin at `point`, X towards the camera.
Rig FrameOnAxis(const Camera& camera, Eigen::Vector3d axis, const Eigen::Vector3d& point) {
  axis.normalize();
  const Eigen::Vector3d to_camera = -point;
  Eigen::Vector3d x = to_camera - to_camera.dot(axis) * axis;
  if (x.norm() < 1e-9 * to_camera.norm()) ThrowInputError("the camera lies on the turntable axis; cannot fix world X");
  x.normalize();
  Rig rig;
  rig.camera = camera;
  rig.R_camera_from_world.col(0) = x;
  rig.R_camera_from_world.col(1) = axis.cross(x);
  rig.R_camera_from_world.col(2) = axis;
  rig.t_camera_from_world_mm = point;
  return rig;
}

// Initial model from an axis direction and point: board pose averaged over the views.
TurntableModel ModelFromAxis(const Camera& camera, const std::vector<BoardView>& views, const Eigen::Vector3d& axis,
                             const Eigen::Vector3d& point, const std::vector<double>& thetas_deg) {
  TurntableModel model;
  model.rig = FrameOnAxis(camera, axis, point);
  model.thetas_deg = thetas_deg;
  std::vector<Eigen::Matrix3d> rotations;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < views.size(); ++i) {
    const Eigen::Isometry3d p = model.rig.CameraFromPlant(thetas_deg[i]).inverse() * views[i].camera_from_board;
    rotations.push_back(p.linear());
    translation += p.translation();
  }
  model.plant_from_board.linear() = MeanRotation(rotations);
  model.plant_from_board.translation() = translation / double(views.size());
  return model;
}

// Re-expresses a model in the frame of docs/formats.md#units-and-frames: Z up the image,
// X towards the camera, the origin table_offset_mm below the lowest inner corner's height along the axis.
TurntableModel Normalize(const TurntableModel& m, const ChessboardPattern& pattern, double table_offset_mm) {
  Eigen::Vector3d axis = m.rig.R_camera_from_world.col(2);
  const Eigen::Vector3d point = m.rig.t_camera_from_world_mm;
  double sign = 1;
  if (axis.y() > 0) {  // camera y points down the image: +Z must point up
    axis = -axis;
    sign = -1;
  }
  const Eigen::Isometry3d camera_from_board = m.rig.CameraFromPlant(0.0) * m.plant_from_board;
  double lowest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < pattern.CornerCount(); ++k) {
    lowest = std::min(lowest, (camera_from_board * pattern.ObjectPoint(k) - point).dot(axis));
  }
  TurntableModel out;
  out.rig = FrameOnAxis(m.rig.camera, axis, point + (lowest - table_offset_mm) * axis);
  out.plant_from_board = out.rig.CameraFromPlant(0.0).inverse() * camera_from_board;
  for (double t : m.thetas_deg) out.thetas_deg.push_back(sign * t);
  return out;
}

std::vector<std::vector<cv::Point2f>> CornerLists(const std::vector<BoardView>& views) {
  std::vector<std::vector<cv::Point2f>> corners;
  for (const auto& v : views) corners.push_back(v.corners);
  return corners;
}

// Joint refinement: world frame (rotation, origin), board pose and the angles of views 1..n.
TurntableModel RefineJointly(const TurntableModel& start, const ChessboardPattern& pattern,
                             const std::vector<BoardView>& views) {
  const auto corners = CornerLists(views);
  const std::size_t n = views.size();
  auto unpack = [&](const Eigen::VectorXd& x) {
    TurntableModel m = start;
    m.rig.R_camera_from_world = RotationFromVector(x.segment<3>(0)) * start.rig.R_camera_from_world;
    m.rig.t_camera_from_world_mm = start.rig.t_camera_from_world_mm + x.segment<3>(3);
    m.plant_from_board.linear() = RotationFromVector(x.segment<3>(6)) * start.plant_from_board.linear();
    m.plant_from_board.translation() = start.plant_from_board.translation() + x.segment<3>(9);
    for (std::size_t i = 1; i < n; ++i) m.thetas_deg[i] = start.thetas_deg[i] + x(Eigen::Index(11 + i)) * kDegPerRad;
    return m;
  };
  const LeastSquaresResult fit = MinimizeLeastSquares(
      [&](const Eigen::VectorXd& x, Eigen::VectorXd* r) {
        const TurntableModel m = unpack(x);
        CornerResiduals(m.rig, pattern, corners, m.thetas_deg, m.plant_from_board, r);
      },
      Eigen::VectorXd::Zero(Eigen::Index(11 + n)));
  return unpack(fit.x);
}

AxisEstimate Finish(const std::string& method, const TurntableModel& model, const ChessboardPattern& pattern,
                    const std::vector<BoardView>& views, double table_offset_mm) {
  const TurntableModel m = Normalize(model, pattern, table_offset_mm);
  AxisEstimate e;
  e.method = method;
  e.rig = m.rig;
  e.view_angles_deg = m.thetas_deg;
  double intercept = 0;
  e.rig.angular_speed_deg_per_s = FitSpeed(SecondsSinceFirst(views), m.thetas_deg, &intercept);
  const ReprojectionStats stats =
      TurntableReprojection(m.rig, pattern, CornerLists(views), m.thetas_deg, m.plant_from_board);
  e.rms_px = stats.rms_px;
  e.max_px = stats.max_px;
  e.view_rms_px = stats.per_view_rms_px;
  return e;
}

}  // namespace

namespace {

// The views of the timestamps file, in capture order (their angles from the nominal speed
// are not used).
std::vector<PosedView> ResolveTurntableViews(const TurntableOptions& options, const Camera& camera) {
  Rig timing_rig;
  timing_rig.camera = camera;
  timing_rig.angular_speed_deg_per_s = options.nominal_speed_deg_per_s;
  ViewSourceOptions source;
  source.timestamps = options.timestamps;
  return ResolveViews(options.images_dir, source, timing_rig);
}

// The board in every view; throws InputError unless all images have the camera's size.
std::vector<DetectedBoard> DetectTurntableBoards(const TurntableOptions& options, const Camera& camera,
                                                 const std::vector<PosedView>& posed,
                                                 const ProgressCallback& progress) {
  std::vector<std::filesystem::path> paths;
  for (const auto& v : posed) paths.push_back(v.image_path);
  std::vector<DetectedBoard> boards = DetectChessboards(paths, options.pattern, progress);
  RequireSameImageSize(boards);
  if (boards.front().image_size != cv::Size(camera.width, camera.height)) {
    ThrowInputError("{} is {}x{} but {} was calibrated at {}x{}; calibrate the camera at the turntable image size",
                    boards.front().path.string(), boards.front().image_size.width, boards.front().image_size.height,
                    options.camera_yml.string(), camera.width, camera.height);
  }
  return boards;
}

// The views whose board was found, with their poses; records every view, and the used
// ones' names and times, in `result`. Throws InputError for fewer than options.min_views.
std::vector<BoardView> UsableBoardViews(const TurntableOptions& options, const Camera& camera,
                                        const std::vector<DetectedBoard>& boards, const std::vector<PosedView>& posed,
                                        TurntableResult* result) {
  std::vector<BoardView> views;
  std::vector<std::string> failed;
  for (std::size_t i = 0; i < boards.size(); ++i) {
    result->views.push_back({boards[i].file_name, boards[i].found, boards[i].reason, -1});
    if (!boards[i].found) {
      failed.push_back(boards[i].file_name);
      continue;
    }
    views.push_back({boards[i].file_name, posed[i].time_ms, boards[i].corners,
                     SolveBoardPose(camera, options.pattern, boards[i].corners)});
  }
  if (int(views.size()) < options.min_views) {
    ThrowInputError(
        "{}: only {} of {} images show a {} chessboard (need {}); failed: {}; check `pattern` or the images",
        options.images_dir.string(), views.size(), boards.size(), options.pattern.ToString(), options.min_views,
        FirstFewViews(failed));
  }
  for (const auto& v : views) {
    result->used_files.push_back(v.file_name);
    result->used_times_ms.push_back(v.time_ms);
  }
  return views;
}

std::vector<Eigen::Vector3d> BoardOrigins(const std::vector<BoardView>& views) {
  std::vector<Eigen::Vector3d> origins;
  for (const auto& v : views) origins.push_back(v.camera_from_board.translation());
  return origins;
}

// Keeps the estimate with the smaller reprojection RMS (least squares on a tie) as the
// result's rig, and how far apart the two axes are.
const AxisEstimate& ChooseEstimate(TurntableResult* result) {
  const AxisEstimate& best =
      result->least_squares.rms_px <= result->paper.rms_px ? result->least_squares : result->paper;
  result->chosen_method = best.method;
  result->rig = best.rig;
  result->estimated_speed_deg_per_s = best.rig.angular_speed_deg_per_s;
  const Eigen::Vector3d a1 = result->paper.rig.R_camera_from_world.col(2);
  const Eigen::Vector3d a2 = result->least_squares.rig.R_camera_from_world.col(2);
  result->axis_difference_deg = std::atan2(a1.cross(a2).norm(), a1.dot(a2)) * kDegPerRad;
  return best;
}

// The per-view RMS of `best` on the used views among all of them.
void AssignViewRms(const AxisEstimate& best, std::vector<CalibrationView>* views) {
  for (std::size_t i = 0, j = 0; i < views->size(); ++i) {
    if ((*views)[i].used) (*views)[i].rms_px = best.view_rms_px[j++];
  }
}

}  // namespace

std::vector<double> UnwrappedAngles(const std::vector<BoardView>& views, const Eigen::Vector3d& axis) {
  std::vector<double> raw;
  const Eigen::Matrix3d R0 = views.front().camera_from_board.linear();
  const Eigen::Matrix3d R0t = R0.transpose();
  for (const auto& v : views) raw.push_back(SignedAngleAbout(v.camera_from_board.linear() * R0t, axis));
  std::vector<double> speeds;
  for (std::size_t i = 1; i < views.size(); ++i) {
    speeds.push_back(WrapDeg(raw[i] - raw[i - 1]) / (views[i].time_ms - views[i - 1].time_ms));
  }
  std::sort(speeds.begin(), speeds.end());
  const double speed = speeds[speeds.size() / 2];
  std::vector<double> angles;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const double predicted = speed * (views[i].time_ms - views.front().time_ms);
    angles.push_back(raw[i] + 360.0 * std::round((predicted - raw[i]) / 360.0));
  }
  return angles;
}

Eigen::Vector3d CircleCentre(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& axis) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= double(points.size());
  const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
  Eigen::MatrixXd A(points.size(), 3);
  Eigen::VectorXd b(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double x = (points[i] - mean).dot(u), y = (points[i] - mean).dot(v);
    A.row(Eigen::Index(i)) << x, y, 1.0;
    b(Eigen::Index(i)) = -(x * x + y * y);
  }
  const Eigen::Vector3d s = A.colPivHouseholderQr().solve(b);
  return mean - 0.5 * s(0) * u - 0.5 * s(1) * v;
}

double FitSpeed(const std::vector<double>& times_s, const std::vector<double>& angles_deg, double* intercept) {
  const double n = double(times_s.size());
  double mt = 0, ma = 0;
  for (std::size_t i = 0; i < times_s.size(); ++i) mt += times_s[i] / n, ma += angles_deg[i] / n;
  double stt = 0, sta = 0;
  for (std::size_t i = 0; i < times_s.size(); ++i) {
    stt += (times_s[i] - mt) * (times_s[i] - mt);
    sta += (times_s[i] - mt) * (angles_deg[i] - ma);
  }
  const double slope = sta / stt;
  *intercept = ma - slope * mt;
  return slope;
}

Eigen::Vector3d MinimumVarianceAxis(const std::vector<Eigen::Vector3d>& origins) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : origins) mean += p / double(origins.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const auto& p : origins) covariance += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
  Eigen::Vector3d axis = eigen.eigenvectors().col(0);
  if (axis.y() > 0) axis = -axis;
  return axis;
}

Eigen::Vector3d MeanRotationAxis(const std::vector<BoardView>& views, const Eigen::Vector3d& reference) {
  const Eigen::Matrix3d R0 = views.front().camera_from_board.linear();
  const Eigen::Matrix3d R0t = R0.transpose();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& v : views) {
    Eigen::Vector3d r = VectorFromRotation(v.camera_from_board.linear() * R0t);
    if (r.dot(reference) < 0) r = -r;
    sum += r;
  }
  return sum.norm() > 0 ? Eigen::Vector3d(sum.normalized()) : reference;
}

std::vector<double> SecondsSinceFirst(const std::vector<BoardView>& views) {
  std::vector<double> times_s;
  for (const auto& v : views) times_s.push_back((v.time_ms - views.front().time_ms) / 1000.0);
  return times_s;
}

double CheckTurnSpan(const std::vector<double>& angles_deg, const TurntableOptions& options) {
  const double span =
      *std::max_element(angles_deg.begin(), angles_deg.end()) - *std::min_element(angles_deg.begin(), angles_deg.end());
  if (span < options.min_turn_deg) {
    ThrowInputError("{}: the usable views span only {:.1f} deg of the turn (need {:.0f}); the axis is ill-conditioned: "
                    "capture the board over a larger part of the turn",
                    options.images_dir.string(), span, options.min_turn_deg);
  }
  return span;
}

void CheckAnglesFollowTimes(const std::vector<BoardView>& views, const AxisEstimate& estimate,
                            const TurntableOptions& options) {
  const double speed = estimate.rig.angular_speed_deg_per_s;
  double intercept = 0;
  const std::vector<double> times_s = SecondsSinceFirst(views);
  FitSpeed(times_s, estimate.view_angles_deg, &intercept);
  for (std::size_t i = 0; i < views.size(); ++i) {
    const double residual = estimate.view_angles_deg[i] - (intercept + speed * times_s[i]);
    if (std::abs(residual) > options.max_angle_residual_deg) {
      ThrowInputError("{}: {} is {:.2f} deg off the constant-speed fit of angle against capture time; check its time "
                      "(times out of order or wrong)",
                      options.timestamps.string(), views[i].file_name, residual);
    }
  }
}

std::optional<std::string> SpeedWarning(double estimated_deg_per_s, const TurntableOptions& options) {
  const double speed = estimated_deg_per_s;
  const double relative = std::abs(speed - options.nominal_speed_deg_per_s) / std::abs(options.nominal_speed_deg_per_s);
  if (!(relative > options.speed_warning_fraction)) return std::nullopt;
  return fmt::format("estimated turntable speed {:.4f} deg/s differs from `speed_deg_s` {} by {:.2f} %; rig.yml uses "
                     "the estimate",
                     speed, options.nominal_speed_deg_per_s, 100 * relative);
}

TurntableResult CalibrateTurntable(const TurntableOptions& options, const ProgressCallback& progress) {
  options.Check();
  TurntableResult result;
  const Camera camera = ReadCameraYaml(options.camera_yml);
  const std::vector<PosedView> posed = ResolveTurntableViews(options, camera);

  auto start = Clock::now();
  const std::vector<DetectedBoard> boards = DetectTurntableBoards(options, camera, posed, progress);
  result.seconds_detect = SecondsSince(start);

  start = Clock::now();
  const std::vector<BoardView> views = UsableBoardViews(options, camera, boards, posed, &result);
  // Paper: minimum-variance direction of the translation vectors, circle centre, angles
  // from the rotation vectors of the relative rotations. Least squares: the mean
  // rotation axis, refined jointly with the board pose and the angles.
  const std::vector<Eigen::Vector3d> origins = BoardOrigins(views);
  const Eigen::Vector3d paper_axis = MinimumVarianceAxis(origins);
  const Eigen::Vector3d rotation_axis = MeanRotationAxis(views, paper_axis);
  const std::vector<double> paper_angles = UnwrappedAngles(views, paper_axis);
  const std::vector<double> ls_angles = UnwrappedAngles(views, rotation_axis);
  result.turn_span_deg = CheckTurnSpan(ls_angles, options);
  const TurntableModel paper_model =
      ModelFromAxis(camera, views, paper_axis, CircleCentre(origins, paper_axis), paper_angles);
  const TurntableModel ls_start =
      ModelFromAxis(camera, views, rotation_axis, CircleCentre(origins, rotation_axis), ls_angles);
  ReportProgress(progress, "turntable fit", 0, 1);
  const TurntableModel ls_model = RefineJointly(ls_start, options.pattern, views);
  ReportProgress(progress, "turntable fit", 1, 1);
  result.paper = Finish("paper", paper_model, options.pattern, views, options.table_offset_mm);
  result.least_squares = Finish("least-squares", ls_model, options.pattern, views, options.table_offset_mm);

  const AxisEstimate& best = ChooseEstimate(&result);
  // Angles must follow the capture times at one speed, or the timestamps are wrong.
  CheckAnglesFollowTimes(views, best, options);
  AssignViewRms(best, &result.views);
  if (auto warning = SpeedWarning(best.rig.angular_speed_deg_per_s, options)) result.warnings.push_back(*warning);
  result.seconds_solve = SecondsSince(start);
  if (!options.out.empty()) WriteRigYaml(options.out, result.rig);
  return result;
}

}  // namespace panicle3d::calibration
