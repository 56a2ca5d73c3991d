#include <algorithm>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/core/timestamps.h"
#include "panicle3d/simulation/simulator.h"
#include "simulation_cache.h"
#include "test_support.h"

namespace panicle3d::simulation {
namespace {

namespace fs = std::filesystem;

SimulateOptions SmallPlant(const fs::path& out, int views, int width, int height) {
  SimulateOptions o;
  o.out_dir = out;
  o.views = views;
  o.rig.width = width;
  o.rig.height = height;
  o.seed = 5;
  o.plant.min_tillers = 12;
  o.plant.max_tillers = 14;
  return o;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// One plant shared by the consistency tests: rendering is the expensive part.
class SimulatedPlant : public ::testing::Test {
 protected:
  // A throwing SetUpTestSuite would show as SKIPPED (which ctest counts as passing): keep
  // the error and fail every test on it.
  static void SetUpTestSuite() {
    try {
      SimulateOptions o = SmallPlant("", 6, 1200, 800);
      o.stage = GrowthStage::kMature;
      root_ = new fs::path(testing::CachedSimulation(o, "consistency"));
      summary_ = new nlohmann::json(nlohmann::json::parse(ReadBytes(*root_ / "simulation.json")));
    } catch (const std::exception& e) {
      setup_error_ = new std::string(e.what());
    }
  }
  void SetUp() override {
    if (setup_error_) FAIL() << "shared set-up failed: " << *setup_error_;
  }
  static void TearDownTestSuite() {
    delete setup_error_;
    delete summary_;
    delete root_;
  }
  static const fs::path& Root() { return *root_; }
  static const nlohmann::json& Summary() { return *summary_; }
  static fs::path* root_;
  static nlohmann::json* summary_;
  static std::string* setup_error_;
};
std::string* SimulatedPlant::setup_error_ = nullptr;
fs::path* SimulatedPlant::root_ = nullptr;
nlohmann::json* SimulatedPlant::summary_ = nullptr;

TEST_F(SimulatedPlant, WritesTheDocumentedLayout) {
  for (const char* file :
       {"timestamps.txt", "truth/rig.yml", "truth/camera.yml", "truth/voxels.ply", "truth/panicles.json",
        "simulation.json", "images/view_000.jpg", "masks/silhouette/view_005.png", "masks/panicle/view_005.png"}) {
    EXPECT_TRUE(fs::exists(Root() / file)) << file;
  }
  EXPECT_EQ(ListImages(Root() / "images").size(), 6u);
  EXPECT_FALSE(fs::exists(Root() / "calib"));
  const auto times = ReadTimestamps(Root() / "timestamps.txt");
  ASSERT_EQ(times.size(), 6u);
  for (std::size_t i = 1; i < times.size(); ++i) {
    EXPECT_NEAR(times[i].time_ms - times[i - 1].time_ms, 2000.0, 30.0);
  }
  const Rig rig = ReadRigYaml(Root() / "truth" / "rig.yml");
  EXPECT_EQ(rig.camera.width, 1200);
  EXPECT_NEAR(rig.camera.fx, 18.0 / 22.3 * 1200, 1e-9);
  EXPECT_DOUBLE_EQ(rig.angular_speed_deg_per_s, 2.0);
  EXPECT_GE(Summary()["plant"]["tillers"].get<int>(), 12);
  EXPECT_LE(Summary()["plant"]["tillers"].get<int>(), 14);
  EXPECT_GT(Summary()["plant"]["grains"].get<int>(), 500);
}

double DistanceToNearest(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& points) {
  double best = 1e300;
  for (const Eigen::Vector3d& q : points) best = std::min(best, (q - p).norm());
  return best;
}

// truth/panicles.json and the `panicle` property of truth/voxels.ply agree with each other
// and with simulation.json: every panicle voxel has its panicle, each record counts its
// own voxels, and each neck and tip lies on its panicle.
TEST_F(SimulatedPlant, PanicleTruthNamesEveryPanicleAndItsVoxels) {
  const nlohmann::json truth = nlohmann::json::parse(ReadBytes(Root() / "truth" / "panicles.json"));
  const nlohmann::json& panicles = truth["panicles"];
  const int count = Summary()["plant"]["panicles"].get<int>();
  ASSERT_EQ(int(panicles.size()), count);
  ASSERT_GT(count, 5);
  const PointCloud voxels = ReadPly(Root() / "truth" / "voxels.ply");
  const PlyScalarField* label = voxels.FindScalar("label");
  const PlyScalarField* panicle = voxels.FindScalar("panicle");
  ASSERT_NE(label, nullptr);
  ASSERT_NE(panicle, nullptr);
  std::vector<std::vector<Eigen::Vector3d>> members(std::size_t(count) + 1);
  for (std::size_t i = 0; i < voxels.points.size(); ++i) {
    const int id = int(panicle->values[i]);
    ASSERT_GE(id, 0);
    ASSERT_LE(id, count);
    ASSERT_EQ(label->values[i] == 1, id > 0) << "voxel " << i;
    members[std::size_t(id)].push_back(voxels.points[i].cast<double>());
  }
  int grains = 0;
  std::size_t panicle_voxels = 0;
  for (int k = 1; k <= count; ++k) {
    const nlohmann::json& r = panicles[std::size_t(k - 1)];
    ASSERT_EQ(r["panicle"].get<int>(), k);
    const auto& own = members[std::size_t(k)];
    EXPECT_EQ(r["voxels"].get<std::size_t>(), own.size()) << "panicle " << k;
    EXPECT_DOUBLE_EQ(r["volume_mm3"].get<double>(), double(own.size()));  // 1 mm voxels
    const auto base = r["base_mm"].get<std::vector<double>>(), tip = r["tip_mm"].get<std::vector<double>>();
    const Eigen::Vector3d neck(base[0], base[1], base[2]), end(tip[0], tip[1], tip[2]);
    // The rachis starts 1.1 mm thick and ends at the branch radius (0.7 mm), with grains
    // around it: its axis points lie within a voxel's reach of its own voxels.
    EXPECT_LT(DistanceToNearest(neck, own), 1.5) << "panicle " << k;
    EXPECT_LT(DistanceToNearest(end, own), 3.0) << "panicle " << k;
    const double length = r["length_mm"].get<double>();
    EXPECT_GE(length, (end - neck).norm() - 1e-9);
    EXPECT_LE(length, 240.0 + 1e-9);  // the generator's longest rachis at scale 1
    EXPECT_GT(length, 50.0);
    EXPECT_GE(r["primary_branches"].get<int>(), 8);
    EXPECT_LE(r["primary_branches"].get<int>(), 14);
    EXPECT_EQ(r["rachis_mm"].size() >= 2, true);
    grains += r["grains"].get<int>();
    panicle_voxels += own.size();
  }
  EXPECT_EQ(grains, Summary()["plant"]["grains"].get<int>());
  EXPECT_EQ(panicle_voxels, Summary()["truth_voxels"]["panicle"].get<std::size_t>());
}

TEST_F(SimulatedPlant, PanicleMaskIsInsideTheSilhouette) {
  for (int i = 0; i < 6; ++i) {
    const std::string stem = ViewStem(i, 6);
    const cv::Mat silhouette = ReadMask(Root() / "masks" / "silhouette" / (stem + ".png"));
    const cv::Mat panicle = ReadMask(Root() / "masks" / "panicle" / (stem + ".png"));
    cv::Mat outside;
    cv::bitwise_and(panicle, ~silhouette, outside);
    EXPECT_EQ(cv::countNonZero(outside), 0) << stem;
    EXPECT_GT(cv::countNonZero(panicle), 1000) << stem;
    // Ripe panicles are a large part of the canopy, but leaves and stems remain.
    EXPECT_GT(cv::countNonZero(silhouette), 3 * cv::countNonZero(panicle) / 2) << stem;
  }
}

// What SFS relies on: truth voxel centres project into the silhouette in every view.
// Also: some panicle voxels are hidden behind leaves in some views (otherwise 3D
// segmentation would be trivial).
TEST_F(SimulatedPlant, TruthVoxelsProjectIntoEverySilhouette) {
  const Rig rig = ReadRigYaml(Root() / "truth" / "rig.yml");
  const auto views = ViewsFromTimestamps(ReadTimestamps(Root() / "timestamps.txt"), rig.angular_speed_deg_per_s);
  const PointCloud truth = ReadPly(Root() / "truth" / "voxels.ply");
  const PlyScalarField* label = truth.FindScalar("label");
  ASSERT_NE(label, nullptr);
  ASSERT_EQ(truth.points.size(), Summary()["truth_voxels"]["total"].get<std::size_t>());
  ASSERT_GT(Summary()["truth_voxels"]["panicle"].get<std::size_t>(), 1000u);
  std::vector<int> hidden_views(truth.points.size(), 0);
  for (const auto& view : views) {
    const std::string stem = fs::path(view.file_name).stem().string();
    const cv::Mat silhouette = ReadMask(Root() / "masks" / "silhouette" / (stem + ".png"));
    const cv::Mat panicle = ReadMask(Root() / "masks" / "panicle" / (stem + ".png"));
    const Eigen::Isometry3d pose = rig.CameraFromPlant(view.theta_deg);
    std::size_t inside = 0;
    for (std::size_t i = 0; i < truth.points.size(); ++i) {
      const Eigen::Vector2d px = rig.camera.Project(pose * truth.points[i].cast<double>());
      const int u = int(std::lround(px.x())), v = int(std::lround(px.y()));
      ASSERT_TRUE(u >= 0 && v >= 0 && u < silhouette.cols && v < silhouette.rows) << "plant leaves the image";
      inside += silhouette.at<std::uint8_t>(v, u) != 0;
      if (label->values[i] == 1 && panicle.at<std::uint8_t>(v, u) == 0) ++hidden_views[i];
    }
    EXPECT_GE(double(inside) / truth.points.size(), 0.99) << view.file_name;
  }
  std::size_t panicle_voxels = 0, hidden_somewhere = 0;
  for (std::size_t i = 0; i < truth.points.size(); ++i) {
    if (label->values[i] != 1) continue;
    ++panicle_voxels;
    hidden_somewhere += hidden_views[i] > 0;
  }
  EXPECT_GT(double(hidden_somewhere) / panicle_voxels, 0.05);
  EXPECT_LT(double(hidden_somewhere) / panicle_voxels, 0.95);
}

// Eq. 1 of the paper (g/b >= 1, r/b >= 1, b+g+r > 80) must find the plant in the
// simulated images: the booth, pot and turntable are background.
TEST_F(SimulatedPlant, PaperColourThresholdFindsThePlant) {
  const cv::Mat image = ReadImage(Root() / "images" / "view_000.jpg");
  const cv::Mat truth = ReadMask(Root() / "masks" / "silhouette" / "view_000.png");
  std::size_t both = 0, either = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b bgr = image.at<cv::Vec3b>(y, x);
      const int b = bgr[0], g = bgr[1], r = bgr[2];
      const bool plant = g >= b && r >= b && b + g + r > 80;
      const bool t = truth.at<std::uint8_t>(y, x) != 0;
      both += plant && t;
      either += plant || t;
    }
  }
  EXPECT_GT(double(both) / either, 0.75);
}

TEST(Simulator, SameSeedGivesTheSameBytes) {
  testing::ScratchDir scratch;
  SimulateOptions a = SmallPlant(scratch / "a", 2, 300, 200);
  SimulateOptions b = SmallPlant(scratch / "b", 2, 300, 200);
  Simulate(a);
  Simulate(b);
  for (const char* file : {"images/view_001.jpg", "masks/silhouette/view_001.png", "masks/panicle/view_000.png",
                           "truth/voxels.ply", "truth/panicles.json", "timestamps.txt", "truth/rig.yml"}) {
    EXPECT_EQ(ReadBytes(scratch / "a" / file), ReadBytes(scratch / "b" / file)) << file;
  }
  SimulateOptions c = SmallPlant(scratch / "c", 2, 300, 200);
  c.seed = 6;
  Simulate(c);
  EXPECT_NE(ReadBytes(scratch / "a" / "truth/voxels.ply"), ReadBytes(scratch / "c" / "truth/voxels.ply"));
}

TEST(Simulator, RefusesToClobberAndLeavesNothingHalfWritten) {
  testing::ScratchDir scratch;
  fs::create_directories(scratch / "taken");
  std::ofstream(scratch / "taken" / "keep.txt") << "precious";
  SimulateOptions o = SmallPlant(scratch / "taken", 1, 64, 48);
  EXPECT_THROW(Simulate(o), InputError);
  EXPECT_EQ(ReadBytes(scratch / "taken" / "keep.txt"), "precious");
  o.views = 0;
  o.out_dir = scratch / "fresh";
  EXPECT_THROW(Simulate(o), InputError);
  std::size_t entries = 0;
  for (const auto& entry : fs::directory_iterator(scratch.path())) {
    (void)entry;
    ++entries;
  }
  EXPECT_EQ(entries, 1u) << "a failed run left files behind";
}

TEST(Simulator, CalibrationSequencesShowTheBoard) {
  testing::ScratchDir scratch;
  SimulateOptions o = SmallPlant(scratch / "cal", 4, 600, 400);
  o.calibration = true;
  o.calibration_intrinsic_views = 15;
  o.write_truth_voxels = false;
  Simulate(o);
  EXPECT_EQ(ListImages(scratch / "cal" / "calib" / "intrinsics").size(), 15u);
  EXPECT_EQ(ReadTimestamps(scratch / "cal" / "calib" / "turntable" / "timestamps.txt").size(), 4u);
  EXPECT_TRUE(fs::exists(scratch / "cal" / "truth" / "calibration.yml"));
  // The board's black and white squares are both there, and nothing else is bright.
  const cv::Mat board = ReadImage(scratch / "cal" / "calib" / "intrinsics" / "board_00.jpg");
  cv::Mat grey;
  cv::cvtColor(board, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey > 180), 2000);
  EXPECT_GT(cv::countNonZero(grey < 40), 2000);
}

}  // namespace
}  // namespace panicle3d::simulation
