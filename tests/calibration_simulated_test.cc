// Calibration against the simulator's exact truth: one small simulation (1500x1000, 24
// views, board sequences with --calibration) shared by the suite through the test cache. Pixel tolerances of the
// issue are for 6000x4000 images and are scaled by width / 6000 here.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/calibration/intrinsics.h"
#include "panicle3d/calibration/overlay.h"
#include "panicle3d/calibration/turntable.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/core/timestamps.h"
#include "panicle3d/simulation/simulator.h"
#include "simulation_cache.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;
using calibration::ChessboardPattern;

constexpr int kWidth = 1500, kHeight = 1000, kViews = 24;
constexpr double kPixelScale = kWidth / 6000.0;

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

class CalibrationSimulated : public ::testing::Test {
 protected:
  // GoogleTest reports a test suite whose SetUpTestSuite throws as SKIPPED, which ctest
  // counts as passing: the failure is kept and every test fails on it instead.
  static void SetUpTestSuite() {
    try {
      SetUpShared();
    } catch (const std::exception& e) {
      setup_error_ = new std::string(e.what());
    }
  }
  void SetUp() override {
    if (setup_error_) FAIL() << "shared set-up failed: " << *setup_error_;
  }
  static void SetUpShared() {
    root_ = new fs::path(fs::temp_directory_path() / ("panicle3d-calibration-sim-" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    simulation::SimulateOptions o;
    o.views = kViews;
    o.rig.width = kWidth;
    o.rig.height = kHeight;
    o.calibration = true;
    o.write_truth_voxels = false;
    o.plant.min_tillers = 1;
    o.plant.max_tillers = 2;
    sim_ = new fs::path(testing::CachedSimulation(o, "calibration"));
    truth_ = new Rig(ReadRigYaml(Sim() / "truth" / "rig.yml"));
    // Height of the board's lowest inner corner above the table top, from the truth pose.
    cv::FileStorage fs((Sim() / "truth" / "calibration.yml").string(), cv::FileStorage::READ);
    cv::Mat R, t;
    fs["R_plant_from_board"] >> R;
    fs["t_plant_from_board_mm"] >> t;
    table_offset_mm_ = std::numeric_limits<double>::infinity();
    const ChessboardPattern pattern;
    for (int k = 0; k < pattern.CornerCount(); ++k) {
      const Eigen::Vector3d p = pattern.ObjectPoint(k);
      const double z = R.at<double>(2, 0) * p.x() + R.at<double>(2, 1) * p.y() + t.at<double>(2);
      table_offset_mm_ = std::min(table_offset_mm_, z);
    }
    calibration::IntrinsicsOptions io;
    io.images_dir = Sim() / "calib" / "intrinsics";
    io.pattern.square_mm = 30;
    io.out = *root_ / "camera.yml";
    intrinsics_ = new calibration::IntrinsicsResult(calibration::CalibrateIntrinsics(io));
    turntable_ = new calibration::TurntableResult(
        calibration::CalibrateTurntable(TurntableOptionsFor(Sim() / "calib" / "turntable", *root_ / "rig.yml")));
  }
  static void TearDownTestSuite() {
    if (root_) fs::remove_all(*root_);
    delete setup_error_;
    delete root_;
    delete sim_;
    delete truth_;
    delete intrinsics_;
    delete turntable_;
  }
  static fs::path Sim() { return *sim_; }
  static calibration::TurntableOptions TurntableOptionsFor(const fs::path& images, const fs::path& out) {
    calibration::TurntableOptions o;
    o.images_dir = images;
    o.pattern.square_mm = 30;
    o.timestamps = images / "timestamps.txt";
    o.camera_yml = *root_ / "camera.yml";
    o.table_offset_mm = table_offset_mm_;
    o.out = out;
    return o;
  }
  // A copy of the turntable images whose timestamps.txt is `times` (files listed only).
  static fs::path TurntableSubset(const testing::ScratchDir& scratch, const std::vector<TimedImage>& times) {
    const fs::path dir = scratch / "turntable";
    fs::create_directories(dir);
    for (const auto& t : times) fs::copy_file(Sim() / "calib" / "turntable" / t.file_name, dir / t.file_name);
    return dir;
  }
  static std::vector<TimedImage> TurntableTimes() {
    return ReadTimestamps(Sim() / "calib" / "turntable" / "timestamps.txt");
  }

  static std::string* setup_error_;
  static fs::path* root_;
  static fs::path* sim_;
  static Rig* truth_;
  static double table_offset_mm_;
  static calibration::IntrinsicsResult* intrinsics_;
  static calibration::TurntableResult* turntable_;
};
std::string* CalibrationSimulated::setup_error_ = nullptr;
fs::path* CalibrationSimulated::root_ = nullptr;
fs::path* CalibrationSimulated::sim_ = nullptr;
Rig* CalibrationSimulated::truth_ = nullptr;
double CalibrationSimulated::table_offset_mm_ = 0;
calibration::IntrinsicsResult* CalibrationSimulated::intrinsics_ = nullptr;
calibration::TurntableResult* CalibrationSimulated::turntable_ = nullptr;

TEST_F(CalibrationSimulated, IntrinsicsMatchTruth) {
  const Camera& c = intrinsics_->camera;
  const Camera& t = truth_->camera;
  EXPECT_NEAR(c.fx / t.fx, 1.0, 0.002);
  EXPECT_NEAR(c.fy / t.fy, 1.0, 0.002);
  EXPECT_NEAR(c.cx, t.cx, 2.0 * kPixelScale);
  EXPECT_NEAR(c.cy, t.cy, 2.0 * kPixelScale);
  EXPECT_LE(intrinsics_->rms_px, 0.3);
  EXPECT_GE(intrinsics_->used_views, 15);
  // Distortion moves a corner pixel of the image by about the truth's amount.
  const Eigen::Vector3d corner_ray = t.Unproject({0.0, 0.0});
  EXPECT_LT((c.Project(corner_ray) - t.Project(corner_ray)).norm(), 2.0 * kPixelScale);
  const Camera read = ReadCameraYaml(*root_ / "camera.yml");
  EXPECT_DOUBLE_EQ(read.fx, c.fx);
  EXPECT_DOUBLE_EQ(read.k1, c.k1);
  cv::FileStorage fs((*root_ / "camera.yml").string(), cv::FileStorage::READ);
  EXPECT_NEAR(double(fs["rms_reprojection_error_px"]), intrinsics_->rms_px, 1e-9);
  EXPECT_EQ(int(fs["per_view_errors"].size()), 20);
}

TEST_F(CalibrationSimulated, TurntableAxisPoseAndAnglesMatchTruth) {
  const calibration::TurntableResult& r = *turntable_;
  const Rig written = ReadRigYaml(*root_ / "rig.yml");
  EXPECT_DOUBLE_EQ(written.angular_speed_deg_per_s, r.rig.angular_speed_deg_per_s);
  EXPECT_GE(r.used_files.size(), 6u);
  EXPECT_GT(r.turn_span_deg, 180.0);

  // Both methods are reported; the chosen one has the lower RMS.
  EXPECT_EQ(r.paper.method, "paper");
  EXPECT_EQ(r.least_squares.method, "least-squares");
  EXPECT_EQ(r.chosen_method == "least-squares", r.least_squares.rms_px <= r.paper.rms_px);
  EXPECT_LT(r.least_squares.rms_px, 0.3);
  EXPECT_LT(r.paper.rms_px, 1.0);

  // Axis direction and position (origin on the axis at the table top), in the camera frame.
  const Eigen::Vector3d axis = r.rig.R_camera_from_world.col(2), true_axis = truth_->R_camera_from_world.col(2);
  EXPECT_LT(AngleDeg(axis, true_axis), 0.05);
  EXPECT_LT(AngleDeg(r.paper.rig.R_camera_from_world.col(2), true_axis), 0.2);
  EXPECT_LT((r.rig.t_camera_from_world_mm - truth_->t_camera_from_world_mm).norm(), 1.0);
  // The world X convention (camera in the x > 0 half-plane) makes the frames agree.
  EXPECT_LT(AngleDeg(r.rig.R_camera_from_world.col(0), truth_->R_camera_from_world.col(0)), 0.05);
  EXPECT_GT(r.rig.CameraCentreInPlant(0).x(), 0);
  EXPECT_NEAR(r.rig.CameraCentreInPlant(0).y(), 0, 1e-6);

  // Per-view angles, free and as rig speed x time, against truth (2 deg/s x elapsed time).
  EXPECT_NEAR(r.estimated_speed_deg_per_s, truth_->angular_speed_deg_per_s, 2e-4);
  EXPECT_TRUE(r.warnings.empty());
  const calibration::AxisEstimate& best = r.chosen_method == "paper" ? r.paper : r.least_squares;
  for (std::size_t i = 0; i < r.used_files.size(); ++i) {
    const double elapsed_s = (r.used_times_ms[i] - r.used_times_ms[0]) / 1000.0;
    const double truth_deg = truth_->angular_speed_deg_per_s * elapsed_s;
    EXPECT_NEAR(best.view_angles_deg[i], truth_deg, 0.05) << r.used_files[i];
    EXPECT_NEAR(r.rig.angular_speed_deg_per_s * elapsed_s, truth_deg, 0.05) << r.used_files[i];
  }
}

TEST_F(CalibrationSimulated, PlantPointsProjectCloseToTruthInEveryView) {
  Rig estimated = turntable_->rig;
  estimated.camera = intrinsics_->camera;
  const std::vector<TimedImage> times = ReadTimestamps(Sim() / "timestamps.txt");
  std::mt19937 random(7);
  std::uniform_real_distribution<double> radius(0, 200), angle(0, 2 * M_PI), height(0, 900);
  double worst = 0;
  for (int n = 0; n < 200; ++n) {
    const double rr = radius(random), a = angle(random);
    const Eigen::Vector3d p(rr * std::cos(a), rr * std::sin(a), height(random));
    for (const auto& view : times) {
      const double dt = view.time_ms - times.front().time_ms;
      const Eigen::Vector2d truth_px =
          truth_->camera.Project(truth_->CameraFromPlant(TurnAngleDeg(truth_->angular_speed_deg_per_s, dt, 0)) * p);
      const Eigen::Vector2d est_px = estimated.camera.Project(
          estimated.CameraFromPlant(TurnAngleDeg(estimated.angular_speed_deg_per_s, dt, 0)) * p);
      worst = std::max(worst, (est_px - truth_px).norm());
    }
  }
  EXPECT_LT(worst, 0.5 * kPixelScale) << "worst plant-point error " << worst << " px";
  RecordProperty("worst_plant_point_px", std::to_string(worst));
}

TEST_F(CalibrationSimulated, CheckWritesOneOverlayPerViewWithSmallErrors) {
  testing::ScratchDir scratch;
  calibration::CheckOptions o;
  o.rig_yml = *root_ / "rig.yml";
  o.pattern.square_mm = 30;
  o.images_dir = Sim() / "calib" / "turntable";
  o.timestamps = o.images_dir / "timestamps.txt";
  o.out_dir = scratch / "check";
  const calibration::CheckResult r = calibration::CheckCalibration(o);
  ASSERT_EQ(r.views.size(), std::size_t(kViews));
  int found = 0;
  for (const auto& v : r.views) {
    EXPECT_TRUE(fs::exists(v.overlay)) << v.overlay;
    const cv::Mat image = cv::imread(v.overlay.string());
    EXPECT_EQ(image.cols, kWidth);
    found += v.found;
  }
  EXPECT_GE(found, 6);
  EXPECT_LT(r.rms_px, 0.3);
  EXPECT_LT(r.max_px, 1.5);
}

// --- bad input: one-line InputError, no output file --------------------------------------

TEST_F(CalibrationSimulated, TurnBelowNinetyDegreesIsIllConditioned) {
  testing::ScratchDir scratch;
  std::vector<TimedImage> times = TurntableTimes();
  times.resize(4);  // 0..45 deg, all four show the board
  const fs::path dir = TurntableSubset(scratch, times);
  WriteTimestamps(dir / "timestamps.txt", times);
  calibration::TurntableOptions o = TurntableOptionsFor(dir, scratch / "rig.yml");
  o.min_views = 4;
  try {
    calibration::CalibrateTurntable(o);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ill-conditioned"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(scratch / "rig.yml"));
}

TEST_F(CalibrationSimulated, BadTimestampsAreRejected) {
  testing::ScratchDir scratch;
  const std::vector<TimedImage> all = TurntableTimes();
  const fs::path dir = TurntableSubset(scratch, all);
  const auto expect_error = [&](const std::vector<TimedImage>& times, const std::string& needle) {
    WriteTimestamps(dir / "timestamps.txt", times);
    try {
      calibration::CalibrateTurntable(TurntableOptionsFor(dir, scratch / "rig.yml"));
      ADD_FAILURE() << "expected an InputError containing " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(scratch / "rig.yml"));
  };
  std::vector<TimedImage> missing = all;
  missing.erase(missing.begin() + 3);
  expect_error(missing, "has no entry");
  std::vector<TimedImage> absent = all;
  absent.push_back({"board_999.jpg", all.back().time_ms + 5000});
  expect_error(absent, "board_999.jpg");
  std::vector<TimedImage> swapped = all;
  std::swap(swapped[1].time_ms, swapped[4].time_ms);  // out of order: angles no longer follow times
  expect_error(swapped, "constant-speed fit");
  // A duplicate time is refused while reading the file.
  std::ofstream(dir / "timestamps.txt") << all[0].file_name << " 1000\n" << all[1].file_name << " 1000\n";
  EXPECT_THROW(calibration::CalibrateTurntable(TurntableOptionsFor(dir, scratch / "rig.yml")), InputError);
}

TEST_F(CalibrationSimulated, SpeedDifferentFromNominalIsWarned) {
  calibration::TurntableOptions o = TurntableOptionsFor(Sim() / "calib" / "turntable", {});
  o.nominal_speed_deg_per_s = 2.1;
  const calibration::TurntableResult r = calibration::CalibrateTurntable(o);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("differs from `speed_deg_s`"), std::string::npos);
  EXPECT_NEAR(r.rig.angular_speed_deg_per_s, 2.0, 2e-4);  // the estimate, not the nominal value
}

TEST_F(CalibrationSimulated, IntrinsicsBadInput) {
  testing::ScratchDir scratch;
  const fs::path dir = scratch / "few";
  fs::create_directories(dir);
  for (int i = 0; i < 4; ++i) {
    const std::string name = fmt::format("board_{:02d}.jpg", i);
    fs::copy_file(Sim() / "calib" / "intrinsics" / name, dir / name);
  }
  calibration::IntrinsicsOptions o;
  o.images_dir = dir;
  o.pattern.square_mm = 30;
  o.out = scratch / "camera.yml";
  try {
    calibration::CalibrateIntrinsics(o);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("only 4 of 4"), std::string::npos) << e.what();
  }
  // Plant images: no board anywhere; the message names the pattern and the failed files.
  o.images_dir = Sim() / "images";
  try {
    calibration::CalibrateIntrinsics(o);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("only 0 of"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("view_000.jpg"), std::string::npos) << e.what();
  }
  // Images of different sizes.
  const cv::Mat small = cv::imread((Sim() / "calib" / "intrinsics" / "board_05.jpg").string());
  cv::Mat resized;
  cv::resize(small, resized, cv::Size(kWidth / 2, kHeight / 2));
  cv::imwrite((dir / "board_05.jpg").string(), resized);
  o.images_dir = dir;
  try {
    calibration::CalibrateIntrinsics(o);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("same size"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(scratch / "camera.yml"));
}

TEST_F(CalibrationSimulated, CliIntrinsicsAndCheckRun) {
  testing::ScratchDir scratch;
  const fs::path tt = Sim() / "calib" / "turntable";
  auto r = testing::RunCli(fmt::format("-q calibrate intrinsics --images {} --pattern 14x9 --square-mm 30 --out {}",
                                       (Sim() / "calib" / "intrinsics").string(), (scratch / "cam.yml").string()),
                           scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find("board_19.jpg"), std::string::npos);
  EXPECT_DOUBLE_EQ(ReadCameraYaml(scratch / "cam.yml").fx, intrinsics_->camera.fx);
  r = testing::RunCli(fmt::format("-q calibrate check --rig {} --images {} --timestamps {} --square-mm 30 --out {}",
                                  (*root_ / "rig.yml").string(), tt.string(), (tt / "timestamps.txt").string(),
                                  (scratch / "check").string()),
                      scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_TRUE(fs::exists(scratch / "check" / "board_000_check.jpg"));
}

}  // namespace
}  // namespace panicle3d
