// Views that disagree with the others (issue 27, item 4), through the CLI on simulated
// plants: one view of a clean plant is broken in each of the ways a booth breaks it (a
// capture time 5 deg off, a hand in the frame, a camera shifted by 20 px, a bit flipped in
// its JPEG). reconstruct must name that view, and only it, in a warning and in
// report.json; --drop-inconsistent-views must carve as if the view had never been taken;
// and clean plants must raise no warning.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/silhouette/silhouette.h"
#include "simulation_cache.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;

// A full turn in 36 views of 600x400 (10 deg apart), carved at 3 mm on a grid that holds
// the whole plant: small enough for 20 seeds, fine enough for a 5 deg error to show.
fs::path Plant(int seed) {
  simulation::SimulateOptions o;
  o.views = 36;
  o.capture_interval_ms = 5000;
  o.rig.width = 600;
  o.rig.height = 400;
  o.seed = std::uint64_t(seed);
  o.write_truth_voxels = false;
  return testing::CachedSimulation(o, "viewcheck");
}
const std::string kGrid = " --voxel-mm 3 --grid-dims 267,267,300 --grid-origin=-400,-400,0";
const std::string kBroken = "view_010.jpg";

// A copy of the plant's images and timestamps that a test may break.
struct Views {
  fs::path images, timestamps;
};
Views CopyViews(const fs::path& plant, const fs::path& dir, const std::string& without = "") {
  Views v{dir / "images", dir / "timestamps.txt"};
  fs::create_directories(v.images);
  for (const auto& entry : fs::directory_iterator(plant / "images")) {
    if (entry.path().filename() != without) fs::copy_file(entry.path(), v.images / entry.path().filename());
  }
  std::istringstream in(testing::Slurp(plant / "timestamps.txt"));
  std::ofstream out(v.timestamps);
  for (std::string line; std::getline(in, line);) {
    if (without.empty() || line.rfind(without + " ", 0) != 0) out << line << "\n";
  }
  return v;
}

void Rewrite(const fs::path& jpeg, const cv::Mat& image) {
  ASSERT_TRUE(cv::imwrite(jpeg.string(), image, {cv::IMWRITE_JPEG_QUALITY, 95}));
}

void ShiftView(const fs::path& jpeg, double dx_px) {
  const cv::Mat image = cv::imread(jpeg.string());
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, dx_px, 0, 1, 0);
  cv::Mat shifted;
  cv::warpAffine(image, shifted, shift, image.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0));
  Rewrite(jpeg, shifted);
}

// A skin-coloured palm with four fingers and a thumb reaching in from the bottom edge
// beside the plant: skin passes eq. 1 (r, g >= b), so it becomes silhouette.
void DrawHand(const fs::path& jpeg) {
  cv::Mat image = cv::imread(jpeg.string());
  const cv::Scalar skin(120, 160, 215);  // BGR
  const int s = image.rows / 10;
  const cv::Point palm(int(image.cols * 0.62), int(image.rows * 0.45));
  cv::ellipse(image, palm, cv::Size(s, s * 6 / 5), 0, 0, 360, skin, cv::FILLED);
  for (int f = 0; f < 4; ++f) {
    cv::rectangle(image, cv::Rect(palm.x - s + f * s / 2, palm.y - s * 13 / 5, s / 3, s * 8 / 5), skin, cv::FILLED);
  }
  cv::rectangle(image, cv::Rect(palm.x + s * 3 / 4, palm.y - s / 2, s * 6 / 5, s / 3), skin, cv::FILLED);
  cv::rectangle(image, cv::Rect(palm.x - s / 2, palm.y + s, s, image.rows), skin, cv::FILLED);
  Rewrite(jpeg, image);
}

void OffsetCaptureTime(const fs::path& timestamps, const std::string& view, double ms) {
  std::istringstream in(testing::Slurp(timestamps));
  std::string text;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(view + " ", 0) == 0) line = fmt::format("{} {:.0f}", view, std::stod(line.substr(view.size())) + ms);
    text += line + "\n";
  }
  testing::WriteText(timestamps, text);
}

// The first single-bit flip in the JPEG's entropy-coded data that visibly damages the
// view: it changes at least a fifth as many silhouette pixels as the view has. Returns
// whether libjpeg reports that file as corrupt.
bool FlipDamagingBit(const fs::path& jpeg) {
  const std::string original = testing::Slurp(jpeg);
  const cv::Mat silhouette = silhouette::ComputeSilhouette(ReadImage(jpeg), {});
  const double needed = 0.2 * double(cv::countNonZero(silhouette));
  const std::size_t scan = original.rfind("\xFF\xDA");
  for (std::size_t at = scan + (original.size() - scan) / 4; at + 16 < original.size(); at += 97) {
    std::string flipped = original;
    flipped[at] = char(flipped[at] ^ 0x01);
    if (static_cast<unsigned char>(flipped[at]) == 0xFF || static_cast<unsigned char>(flipped[at - 1]) == 0xFF)
      continue;
    testing::WriteText(jpeg, flipped);
    CorruptImageLog log;
    cv::Mat changed;
    cv::absdiff(silhouette::ComputeSilhouette(ReadImage(jpeg, 1, &log), {}), silhouette, changed);
    if (cv::countNonZero(changed) >= needed) return !log.Lines().empty();
  }
  ADD_FAILURE() << "no damaging bit flip found in " << jpeg;
  return false;
}

testing::CommandResult Reconstruct(const fs::path& plant, const Views& views, const fs::path& out,
                                   const std::string& extra = "") {
  return testing::RunCli(fmt::format("-q reconstruct --images {} --rig {} --timestamps {}{} --out {}{}",
                                     views.images.string(), (plant / "truth" / "rig.yml").string(),
                                     views.timestamps.string(), kGrid, out.string(), extra),
                         out.parent_path());
}

nlohmann::json ViewConsistency(const fs::path& out) {
  return nlohmann::json::parse(testing::Slurp(out / "report.json")).at("view_consistency");
}

std::vector<std::string> InconsistencyWarnings(const fs::path& out) {
  std::vector<std::string> found;
  const nlohmann::json report = nlohmann::json::parse(testing::Slurp(out / "report.json"));
  for (const auto& w : report.at("warnings")) {
    const std::string text = w.get<std::string>();
    if (text.find("inconsistent with the other views") != std::string::npos) found.push_back(text);
  }
  return found;
}

// Exactly the broken view is named: in report.json, in one warning, and on stderr; and
// `measure` ("unexplained" or "carved_alone"; empty: either) is what gave it away.
void ExpectOnlyBrokenViewFlagged(const testing::CommandResult& r, const fs::path& out, const std::string& measure) {
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const nlohmann::json check = ViewConsistency(out);
  EXPECT_TRUE(check.at("assessed").get<bool>());
  EXPECT_EQ(check.at("inconsistent"), nlohmann::json::array({kBroken})) << check.at("inconsistent").dump();
  for (const auto& view : check.at("views")) {
    if (view.at("name") != kBroken) continue;
    const double z = measure.empty()
                         ? std::max(view.at("unexplained_z").get<double>(), view.at("carved_alone_z").get<double>())
                         : view.at(measure + "_z").get<double>();
    EXPECT_GT(z, check.at("max_z").get<double>()) << view.dump();
  }
  const std::vector<std::string> warnings = InconsistencyWarnings(out);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].rfind(kBroken + ": inconsistent", 0), 0u) << warnings[0];
  EXPECT_NE(warnings[0].find("likely"), std::string::npos) << warnings[0];
  EXPECT_NE(r.stderr_text.find(kBroken + ": inconsistent with the other views"), std::string::npos) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("--drop-inconsistent-views"), std::string::npos) << "the flag, named as typed";
}

// Clean plants, seeds 1-20 in four blocks of five: each block renders its plants, which
// under the sanitizers takes most of a test's time limit.
class CleanPlants : public ::testing::TestWithParam<int> {};

TEST_P(CleanPlants, RaiseNoWarning) {
  testing::ScratchDir scratch;
  double worst_unexplained = 0, worst_alone = 0;
  for (int seed = GetParam(); seed < GetParam() + 5; ++seed) {
    const fs::path plant = Plant(seed), out = scratch / fmt::format("seed{}", seed);
    const auto r = Reconstruct(plant, {plant / "images", plant / "timestamps.txt"}, out);
    ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
    const nlohmann::json check = ViewConsistency(out);
    ASSERT_TRUE(check.at("assessed").get<bool>()) << seed;
    EXPECT_TRUE(check.at("inconsistent").empty()) << "seed " << seed << ": " << check.at("inconsistent").dump();
    EXPECT_TRUE(InconsistencyWarnings(out).empty()) << seed;
    ASSERT_EQ(check.at("views").size(), 36u);
    for (const auto& view : check.at("views")) {
      worst_unexplained = std::max(worst_unexplained, view.at("unexplained_z").get<double>());
      worst_alone = std::max(worst_alone, view.at("carved_alone_z").get<double>());
    }
  }
  RecordProperty("worst_unexplained_z", fmt::format("{:.2f}", worst_unexplained));
  RecordProperty("worst_carved_alone_z", fmt::format("{:.2f}", worst_alone));
  std::printf("clean plants, seeds %d-%d: largest robust z unexplained %.2f, carved alone %.2f\n", GetParam(),
              GetParam() + 4, worst_unexplained, worst_alone);
}

INSTANTIATE_TEST_SUITE_P(CliViewConsistency, CleanPlants, ::testing::Values(1, 6, 11, 16));

// The tiny plants of the other CLI tests span 44 deg in 12 views: the first and last see
// parts no other view sees and carve more on their own, which must not flag them.
TEST(CliViewConsistency, ThePartialTurnsEndViewsAreNotFlagged) {
  testing::ScratchDir scratch;
  for (const int seed : {1, 2, 3}) {
    const fs::path plant = testing::TinyPlant(seed), out = scratch / fmt::format("seed{}", seed);
    const auto r = Reconstruct(plant, {plant / "images", plant / "timestamps.txt"}, out);
    ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
    const nlohmann::json check = ViewConsistency(out);
    ASSERT_TRUE(check.at("assessed").get<bool>());
    EXPECT_TRUE(check.at("inconsistent").empty()) << "seed " << seed << ": " << check.at("inconsistent").dump();
    const nlohmann::json& views = check.at("views");
    ASSERT_EQ(views.size(), 12u);
    for (std::size_t v = 0; v < views.size(); ++v) {
      EXPECT_EQ(views[v].at("at_turn_edge").get<bool>(), v == 0 || v == 11) << views[v].dump();
    }
  }
}

TEST(CliViewConsistency, ACaptureTimeFiveDegreesOffIsNamed) {
  testing::ScratchDir scratch;
  const fs::path plant = Plant(1);
  const Views views = CopyViews(plant, scratch / "views");
  const double speed = ReadRigYaml(plant / "truth" / "rig.yml").angular_speed_deg_per_s;
  OffsetCaptureTime(views.timestamps, kBroken, 5.0 / speed * 1000.0);
  const auto r = Reconstruct(plant, views, scratch / "out");
  ExpectOnlyBrokenViewFlagged(r, scratch / "out", "carved_alone");
}

TEST(CliViewConsistency, AHandInTheFrameIsNamed) {
  testing::ScratchDir scratch;
  const fs::path plant = Plant(1);
  const Views views = CopyViews(plant, scratch / "views");
  DrawHand(views.images / kBroken);
  const auto r = Reconstruct(plant, views, scratch / "out");
  ExpectOnlyBrokenViewFlagged(r, scratch / "out", "unexplained");
}

TEST(CliViewConsistency, AViewShiftedByTwentyPixelsIsNamed) {
  testing::ScratchDir scratch;
  const fs::path plant = Plant(1);
  const Views views = CopyViews(plant, scratch / "views");
  ShiftView(views.images / kBroken, 20);
  const auto r = Reconstruct(plant, views, scratch / "out");
  ExpectOnlyBrokenViewFlagged(r, scratch / "out", "carved_alone");
}

// A flipped bit that damages the view is refused as corrupt data; accepted with
// --allow-corrupt-images, the damage is what the check then names.
TEST(CliViewConsistency, ABitFlippedJpegIsRefusedOrNamed) {
  testing::ScratchDir scratch;
  const fs::path plant = Plant(1);
  const Views views = CopyViews(plant, scratch / "views");
  ASSERT_TRUE(FlipDamagingBit(views.images / kBroken)) << "libjpeg reports the damaging flip";
  const auto refused = Reconstruct(plant, views, scratch / "refused");
  EXPECT_EQ(refused.exit_code, 1) << refused.stderr_text;
  EXPECT_NE(refused.stderr_text.find(kBroken + ": corrupt or truncated JPEG data"), std::string::npos)
      << refused.stderr_text;
  EXPECT_FALSE(fs::exists(scratch / "refused"));
  const auto accepted = Reconstruct(plant, views, scratch / "out", " --allow-corrupt-images");
  ExpectOnlyBrokenViewFlagged(accepted, scratch / "out", "");
}

void ExpectSameFiles(const fs::path& a, const fs::path& b, const std::vector<std::string>& files) {
  for (const std::string& file : files) EXPECT_EQ(testing::Slurp(a / file), testing::Slurp(b / file)) << file;
}

// Dropping the view gives the SRM and SSRM of the plant photographed without it, byte
// for byte, and report.json says which view was dropped.
TEST(CliViewConsistency, DroppingAnInconsistentViewCarvesAsIfItWereNeverTaken) {
  testing::ScratchDir scratch;
  const fs::path plant = Plant(1);
  const Views views = CopyViews(plant, scratch / "views");
  ShiftView(views.images / kBroken, 20);
  const auto dropped = Reconstruct(plant, views, scratch / "dropped", " --drop-inconsistent-views");
  ASSERT_EQ(dropped.exit_code, 0) << dropped.stderr_text;
  const nlohmann::json check = ViewConsistency(scratch / "dropped");
  EXPECT_EQ(check.at("dropped"), nlohmann::json::array({kBroken}));
  EXPECT_NE(dropped.stderr_text.find("carved again without"), std::string::npos) << dropped.stderr_text;

  const Views fewer = CopyViews(plant, scratch / "fewer", kBroken);
  const auto without = Reconstruct(plant, fewer, scratch / "without");
  ASSERT_EQ(without.exit_code, 0) << without.stderr_text;
  EXPECT_TRUE(ViewConsistency(scratch / "without").at("inconsistent").empty());
  ExpectSameFiles(scratch / "dropped", scratch / "without", {"SRM.ply", "SSRM.ply"});
}

// In `run` the dropped view's votes go too: the panicle models equal those of a run
// without the view.
TEST(CliViewConsistency, RunDropsTheViewFromVotingToo) {
  testing::ScratchDir scratch;
  const fs::path plant = Plant(1);
  const Views views = CopyViews(plant, scratch / "views");
  ShiftView(views.images / kBroken, 20);
  const Views fewer = CopyViews(plant, scratch / "fewer", kBroken);
  const auto run = [&](const Views& v, const fs::path& out, const std::string& extra) {
    return testing::RunCli(fmt::format("-q run --images {} --rig {} --timestamps {}{} --panicle-masks {} --out {}{}",
                                       v.images.string(), (plant / "truth" / "rig.yml").string(), v.timestamps.string(),
                                       kGrid, (plant / "masks" / "panicle").string(), out.string(), extra),
                           scratch.path());
  };
  const auto dropped = run(views, scratch / "dropped", " --drop-inconsistent-views");
  ASSERT_EQ(dropped.exit_code, 0) << dropped.stderr_text;
  const auto without = run(fewer, scratch / "without", "");
  ASSERT_EQ(without.exit_code, 0) << without.stderr_text;
  EXPECT_EQ(ViewConsistency(scratch / "dropped").at("dropped"), nlohmann::json::array({kBroken}));
  const nlohmann::json counts = nlohmann::json::parse(testing::Slurp(scratch / "without" / "report.json")).at("counts");
  EXPECT_GT(counts.at("PM").get<int>(), 0) << "a run with panicles to compare";
  ExpectSameFiles(scratch / "dropped", scratch / "without", {"SRM.ply", "SSRM.ply", "PM.ply", "SPM.ply"});
}

TEST(CliViewConsistency, TheCheckCanBeTurnedOffButNotDroppedWithout) {
  testing::ScratchDir scratch;
  const fs::path plant = Plant(1);
  const Views views = CopyViews(plant, scratch / "views");
  ShiftView(views.images / kBroken, 20);
  const auto off = Reconstruct(plant, views, scratch / "off", " --inconsistent-view-z 0");
  ASSERT_EQ(off.exit_code, 0) << off.stderr_text;
  const nlohmann::json check = ViewConsistency(scratch / "off");
  EXPECT_FALSE(check.at("assessed").get<bool>());
  EXPECT_TRUE(check.at("views").empty()) << "nothing measured, nothing listed";
  EXPECT_TRUE(InconsistencyWarnings(scratch / "off").empty());
  const nlohmann::json report = nlohmann::json::parse(testing::Slurp(scratch / "off" / "report.json"));
  ASSERT_FALSE(report.at("stages").empty());
  for (const auto& stage : report.at("stages")) EXPECT_NE(stage.at("name"), "view_check");
  const auto conflict =
      Reconstruct(plant, views, scratch / "conflict", " --inconsistent-view-z 0 --drop-inconsistent-views");
  EXPECT_EQ(conflict.exit_code, 1) << conflict.stderr_text;
  EXPECT_NE(conflict.stderr_text.find("--drop-inconsistent-views"), std::string::npos) << conflict.stderr_text;
  EXPECT_NE(conflict.stderr_text.find("--inconsistent-view-z"), std::string::npos) << conflict.stderr_text;
  EXPECT_FALSE(fs::exists(scratch / "conflict"));
}

}  // namespace
}  // namespace panicle3d
