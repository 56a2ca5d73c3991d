// The bad-input matrix of issues 3-6 and 27 through the CLI: every case must exit 1 with exactly
// one line on stderr naming the offending file or option, and leave no output behind.
// Each case runs on a handful of tiny files (64x48 views, a 16^3 grid), so one case costs
// about one CLI start, which under ASan is ~3.5 s of CPU (loading and initialising
// libtorch, PCL and OpenCV). The cases therefore run concurrently inside one test, and the
// default set is one case per bad-input kind the issues name; the remaining variants run
// with PANICLE3D_FULL_BAD_INPUT_MATRIX=1.
//
// Bad-input cases tested elsewhere, not repeated here:
//   - rig of another image size, silhouettes that are empty in every view, a grid that
//     carves everything, a grid too big for --memory-gb, refusing to overwrite --out:
//     ReconstructCli.BadInputIsReportedInOneLine (reconstruct_simulated_test.cc);
//   - a turn covering < 90 deg, timestamps out of step with the speed, fewer than 5 usable
//     intrinsics views: CalibrationSimulated.* (calibration_simulated_test.cc);
//   - a --pattern that does not match the board: CalibrationOpenCvDoc.CliRejectsAWrongPattern...;
//   - a wrong-architecture or truncated model file, labels without panicles:
//     Segmentation2dModel.BadModelFilesAreInputErrors / BadLabelsAreInputErrorsNamingTheFile;
//   - simulate's option checks and an unwritable --out: CliSimulate.*;
//   - every malformed PLY / YAML / timestamps syntax: core_*_test.cc and fuzz_corpus_test.cc.
// "Non-monotonic" times are not an error by design (docs/formats.md#timestamps-file: lines
// may come in any order, views are ordered by time); the time-related cases are equal
// times, a duplicate file, and times that do not parse.
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "panicle3d/core/image_io.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/core/rig_io.h"
#include "test_support.h"

namespace panicle3d {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 64, kHeight = 48, kViews = 4;

std::string ViewName(int i, const char* extension = ".png") { return "view_00" + std::to_string(i) + extension; }

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// A green box in the middle of a dark booth: eq. 1 keeps exactly the box.
cv::Mat View(int width = kWidth, int height = kHeight) {
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(10, 10, 10));
  image(cv::Rect(width * 3 / 8, height / 4, width / 4, height / 2)).setTo(cv::Scalar(20, 200, 100));
  return image;
}

cv::Mat Mask(int width = kWidth, int height = kHeight, int value = 255) {
  cv::Mat mask(height, width, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(width * 3 / 8, height / 4, width / 4, height / 8)).setTo(value);
  return mask;
}

std::string Timestamps(int views = kViews) {
  std::string text;
  for (int i = 0; i < views; ++i) text += ViewName(i) + " " + std::to_string(45000 * i) + "\n";  // 90 deg apart
  return text;
}

// Camera 500 mm from the turntable axis, looking along +y at the middle of the grid.
Rig TestRig() {
  Rig rig;
  rig.camera.width = kWidth;
  rig.camera.height = kHeight;
  rig.camera.fx = rig.camera.fy = 60;
  rig.camera.cx = kWidth / 2.0;
  rig.camera.cy = kHeight / 2.0;
  rig.R_camera_from_world << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  rig.t_camera_from_world_mm = Eigen::Vector3d(0, 64, 500);
  rig.angular_speed_deg_per_s = 2.0;
  return rig;
}

// Every input the cases start from, all valid; a case's setup then breaks one thing.
void MakeInputs(const fs::path& d) {
  for (const char* sub : {"images", "masks", "labels", "pred", "truth2d", "plain", "empty"}) {
    fs::create_directories(d / sub);
  }
  for (int i = 0; i < kViews; ++i) {
    WriteImage(d / "images" / ViewName(i), View());
    WriteMask(d / "masks" / ViewName(i), Mask());
    WriteMask(d / "labels" / ViewName(i), Mask());
    WriteMask(d / "pred" / ViewName(i), Mask());
    WriteMask(d / "truth2d" / ViewName(i), Mask());
  }
  for (int i = 0; i < 3; ++i) WriteImage(d / "plain" / ("board_" + std::to_string(i) + ".png"), View());
  WriteText(d / "timestamps.txt", Timestamps());
  WriteRigYaml(d / "rig.yml", TestRig());
  WriteCameraYaml(d / "camera.yml", TestRig().camera);

  // evaluate 3d inputs: an SRM of two voxels, a PM of one, truth with labels.
  PointCloud srm;
  srm.points = {{4, 4, 4}, {12, 4, 4}};
  WritePly(d / "SRM.ply", srm);
  PointCloud pm;
  pm.points = {{4, 4, 4}};
  WritePly(d / "PM.ply", pm);
  PointCloud truth = srm;
  truth.scalars.push_back({"label", PlyScalarType::kUChar, {1, 0}});
  WritePly(d / "truth.ply", truth);
}

const std::string kGrid = " --grid-origin -64,-64,0 --grid-dims 16,16,16 --voxel-mm 8";
const std::string kViewsArgs = " --images {d}/images --rig {d}/rig.yml --timestamps {d}/timestamps.txt";
const std::string kReconstruct = "reconstruct" + kViewsArgs + kGrid + " --out {d}/out";
const std::string kRun = "run" + kViewsArgs + kGrid + " --seed-mm 16 --panicle-masks {d}/masks --out {d}/out";
const std::string kTrain = "train --images {d}/images --labels {d}/labels --epochs 1 --out {d}/out.pt";

struct Case {
  bool core;  // in the default set
  std::string name;
  std::function<void(const fs::path&)> setup;  // breaks one input (may be empty)
  std::string arguments;                       // "{d}" is the case's folder
  std::string needle;                          // the file or option the message must name
};

void Nothing(const fs::path&) {}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

std::vector<Case> Cases() {
  auto write_text = [](const std::string& file, const std::string& text) {
    return [=](const fs::path& d) { WriteText(d / file, text); };
  };
  auto write_mask = [](const std::string& file, cv::Mat mask) {
    return [=](const fs::path& d) {
      // WriteMask would turn 7 into 255; cv::imwrite keeps the bad values.
      ASSERT_TRUE(cv::imwrite((d / file).string(), mask));
    };
  };
  return {
      // --- views and poses (issue 3 "Bad input", docs/formats.md#image-sequences) ------------
      {true, "MissingImageFolder", Nothing, Replace(kReconstruct, "{d}/images", "{d}/absent"), "absent"},
      {true, "CorruptJpeg",
       [](const fs::path& d) {
         fs::remove(d / "images" / ViewName(1));
         std::vector<uchar> jpeg;
         cv::imencode(".jpg", View(), jpeg);
         jpeg.resize(jpeg.size() / 2);  // truncated mid-scan
         WriteText(d / "images" / ViewName(1, ".jpg"), std::string(jpeg.begin(), jpeg.end()));
         WriteText(d / "timestamps.txt", Replace(Timestamps(), ViewName(1), ViewName(1, ".jpg")));
       },
       kReconstruct, ViewName(1, ".jpg")},
      {true, "PngWithACrcError",
       [](const fs::path& d) {
         std::string png = testing::Slurp(d / "images" / ViewName(2));
         png[png.find("IDAT") + 6] ^= 0x5A;  // image data changed, its CRC no longer matches
         WriteText(d / "images" / ViewName(2), png);
       },
       kReconstruct, ViewName(2)},
      {false, "JpegWithDamagedData",
       [](const fs::path& d) {
         fs::remove(d / "images" / ViewName(3));
         WriteImage(d / "images" / ViewName(3, ".jpg"), View());
         testing::DamageJpeg(d / "images" / ViewName(3, ".jpg"), 5);
         WriteText(d / "timestamps.txt", Replace(Timestamps(), ViewName(3), ViewName(3, ".jpg")));
       },
       kRun, ViewName(3, ".jpg")},
      {false, "ImageOfAnotherSize", [](const fs::path& d) { WriteImage(d / "images" / ViewName(2), View(32, 24)); },
       kReconstruct, ViewName(2)},
      {true, "ExifTimesFromViewsWithoutExif", Nothing,
       Replace(kReconstruct, "--timestamps {d}/timestamps.txt", "--timestamps exif"), ViewName(0)},
      {true, "DropInconsistentViewsWithTheCheckOff", Nothing,
       kReconstruct + " --inconsistent-view-z 0 --drop-inconsistent-views", "--drop-inconsistent-views"},
      {true, "TimestampsNameAnAbsentFile", write_text("timestamps.txt", Timestamps() + "view_009.png 200000\n"),
       kReconstruct, "view_009.png"},
      {false, "TimestampsMissAnImage", write_text("timestamps.txt", Timestamps(kViews - 1)), kReconstruct, ViewName(3)},
      {false, "TimestampsListAFileTwice", write_text("timestamps.txt", Timestamps() + "view_000.png 200000\n"),
       kReconstruct, "timestamps.txt"},
      {true, "TimestampsRepeatATime", write_text("timestamps.txt", Timestamps() + "view_004.png 90000\n"), kReconstruct,
       "timestamps.txt"},
      {false, "TimestampsWithoutANumber", write_text("timestamps.txt", Replace(Timestamps(), " 135000", " soon")),
       kReconstruct, "timestamps.txt"},
      {false, "AnglesFileWithExtraField", write_text("angles.txt", "view_000.png 0 deg\n"),
       Replace(kReconstruct, "--timestamps {d}/timestamps.txt", "--angles-file {d}/angles.txt"), "angles.txt"},
      {false, "ViewsEvenlyOfAnotherCount", Nothing,
       Replace(kReconstruct, "--timestamps {d}/timestamps.txt", "--views-evenly 3"), "--views-evenly"},
      {false, "TwoViewSources", Nothing, kReconstruct + " --views-evenly 4", "--timestamps"},
      {true, "RigYamlSyntax", write_text("rig.yml", "image_width: [64, 48\n"), kReconstruct, "rig.yml"},
      {false, "RigWithoutSpeed",
       [](const fs::path& d) {
         std::ifstream in(d / "rig.yml");
         std::string text((std::istreambuf_iterator<char>(in)), {});
         text = text.substr(0, text.find("angular_speed_deg_per_s"));
         WriteText(d / "rig.yml", text);
       },
       kReconstruct, "angular_speed_deg_per_s"},
      {false, "RigNotARotation",
       [](const fs::path& d) {
         // R(0,0) = 2 by editing the text: WriteRigYaml would refuse it.
         std::ifstream in(d / "rig.yml");
         std::string text((std::istreambuf_iterator<char>(in)), {});
         const std::size_t at = text.find("data", text.find("R_camera_from_world"));
         text.replace(text.find('[', at) + 1, 3, " 2.");
         WriteText(d / "rig.yml", text);
       },
       kReconstruct, "R_camera_from_world"},
      {false, "SilhouettesOfAnotherSize",
       [](const fs::path& d) {
         fs::create_directories(d / "sil");
         for (int i = 0; i < kViews; ++i) WriteMask(d / "sil" / ViewName(i), Mask(32, 24));
       },
       kReconstruct + " --silhouettes {d}/sil", "sil"},
      // --- grids and options (issue 4) --------------------------------------------------------
      {true, "GridWithZeroVoxels", Nothing, kReconstruct + " --grid-dims 0,16,16", "--grid-dims"},
      {false, "GridWithNegativeVoxelSize", Nothing, kReconstruct + " --voxel-mm -8", "--voxel-mm"},
      {false, "GridDimsWithTwoValues", Nothing, Replace(kReconstruct, "16,16,16", "16,16"), "--grid-dims"},
      {false, "GridBeyondAnyIndex", Nothing, kReconstruct + " --grid-dims 2000000000,2000000000,2000000000",
       "--grid-dims"},
      {false, "DecodeReductionThree", Nothing, kReconstruct + " --decode-reduction 3", "--decode-reduction"},
      {true, "SilhouettesOfACorruptImage", write_text("images/" + ViewName(3), "not a png"),
       "silhouettes --images {d}/images --out {d}/out", ViewName(3)},
      {false, "SilhouetteMethodUnknown", Nothing, "silhouettes --images {d}/images --method nope --out {d}/out",
       "--method"},
      // --- run (issue 6) ---------------------------------------------------------------------
      {false, "PanicleViewsMoreThanViews", Nothing, kRun + " --panicle-views 5", "--panicle-views"},
      {false, "PanicleViewsNegative", Nothing, kRun + " --panicle-views -1", "--panicle-views"},
      {false, "PanicleThresholdOne", Nothing, kRun + " --panicle-threshold 1", "--panicle-threshold"},
      {true, "CoarseRuleUnknown", Nothing, kRun + " --coarse-rule paper", "--coarse-rule"},
      {false, "MajorityMarginOne", Nothing, kRun + " --majority-margin 1", "--majority-margin"},
      {false, "PanicleViewListNamesNoView", Nothing, kRun + " --panicle-view-list nope.png", "nope.png"},
      {false, "PanicleMaskMissing", [](const fs::path& d) { fs::remove(d / "masks" / ViewName(2)); }, kRun,
       ViewName(2)},
      {true, "PanicleMaskOfAnotherSize", write_mask("masks/" + ViewName(1), Mask(32, 24)), kRun, ViewName(1)},
      {false, "PanicleMaskWithOtherValues", write_mask("masks/" + ViewName(1), Mask(kWidth, kHeight, 7)), kRun,
       ViewName(1)},
      {false, "RunWithUnreadableModel", write_text("model.pt", "not a model"),
       Replace(kRun, "--panicle-masks {d}/masks", "--model {d}/model.pt"), "model.pt"},
      {false, "RunWithoutModelOrMasks", Nothing, Replace(kRun, "--panicle-masks {d}/masks", ""), "--model"},
      // --- 2D segmentation (issue 5) ---------------------------------------------------------
      {true, "SegmentWithUnreadableModel", write_text("model.pt", "not a model"),
       "segment --model {d}/model.pt --images {d}/images --out {d}/out", "model.pt"},
      {false, "SegmentWithMissingModel", Nothing, "segment --model {d}/absent.pt --images {d}/images --out {d}/out",
       "absent.pt"},
      {true, "TrainOnAnEmptyFolder", Nothing, Replace(kTrain, "{d}/images", "{d}/empty"), "empty"},
      {false, "TrainImageWithoutLabel", [](const fs::path& d) { fs::remove(d / "labels" / ViewName(2)); }, kTrain,
       ViewName(2)},
      {false, "TrainLabelOfAnotherSize", write_mask("labels/" + ViewName(1), Mask(32, 24)), kTrain, ViewName(1)},
      {true, "TrainLabelWithOtherValues", write_mask("labels/" + ViewName(1), Mask(kWidth, kHeight, 7)), kTrain,
       ViewName(1)},
      {false, "Evaluate2dMaskOfAnotherSize", write_mask("pred/" + ViewName(0), Mask(32, 24)),
       "evaluate 2d --pred {d}/pred --truth {d}/truth2d --json {d}/out.json", ViewName(0)},
      {false, "Evaluate2dPredictionWithoutTruth", [](const fs::path& d) { fs::remove(d / "truth2d" / ViewName(3)); },
       "evaluate 2d --pred {d}/pred --truth {d}/truth2d --json {d}/out.json", ViewName(3)},
      // --- evaluate 3d (issue 6) -------------------------------------------------------------
      {true, "Evaluate3dCorruptPly", write_text("SRM.ply", "ply\nformat ascii 1.0\nelement vertex 2\nend_header\n"),
       "evaluate 3d --srm {d}/SRM.ply --pred {d}/PM.ply --truth {d}/truth.ply --json {d}/out.json" + kGrid, "SRM.ply"},
      {false, "Evaluate3dEmptySrm", [](const fs::path& d) { WritePly(d / "SRM.ply", PointCloud{}); },
       "evaluate 3d --srm {d}/SRM.ply --pred {d}/PM.ply --truth {d}/truth.ply --json {d}/out.json" + kGrid, "SRM.ply"},
      {false, "Evaluate3dTruthWithoutLabels",
       [](const fs::path& d) { fs::copy_file(d / "SRM.ply", d / "truth.ply", fs::copy_options::overwrite_existing); },
       "evaluate 3d --srm {d}/SRM.ply --pred {d}/PM.ply --truth {d}/truth.ply --json {d}/out.json" + kGrid,
       "truth.ply"},
      // --- outputs that would destroy inputs, and checks made before the work --------------
      {true, "RunOutIsTheImagesFolder", Nothing, Replace(kRun, "--out {d}/out", "--out {d}/images --overwrite"),
       "--out"},
      {false, "RunOutHoldsTheInputs", Nothing, Replace(kRun, "--out {d}/out", "--out {d} --overwrite"), "--out"},
      {false, "ReconstructOutIsTheImagesFolder", Nothing,
       Replace(kReconstruct, "--out {d}/out", "--out {d}/images --overwrite"), "--out"},
      {true, "SilhouettesIntoTheImagesFolder", Nothing, "silhouettes --images {d}/images --out {d}/images", "--out"},
      {false, "ReconstructOutNameTooLong", Nothing, kReconstruct + std::string(250, 'x'), "too long"},
      {true, "RunWithAnAbsentTruth", Nothing, kRun + " --truth {d}/absent.ply", "absent.ply"},
      {false, "Evaluate3dJsonOntoAFifo", [](const fs::path& d) { ASSERT_EQ(::mkfifo((d / "fifo").c_str(), 0600), 0); },
       "evaluate 3d --srm {d}/SRM.ply --pred {d}/PM.ply --truth {d}/truth.ply --json {d}/fifo" + kGrid, "fifo"},
      {false, "Evaluate3dVertexCountBeyond64Bits",
       write_text("PM.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551617\n"
                            "property float x\nproperty float y\nproperty float z\nend_header\n"),
       "evaluate 3d --srm {d}/SRM.ply --pred {d}/PM.ply --truth {d}/truth.ply --json {d}/out.json" + kGrid, "PM.ply"},
      {true, "ReconstructWithTheGridBehindEveryCamera",
       [](const fs::path& d) {
         Rig rig = TestRig();
         rig.t_camera_from_world_mm.z() = -500;
         WriteRigYaml(d / "rig.yml", rig);
       },
       kReconstruct, "rig.yml"},
      // --- calibration (issue 3) -------------------------------------------------------------
      {false, "IntrinsicsWithoutBoards", Nothing,
       "calibrate intrinsics --images {d}/plain --pattern 9x6 --square-mm 25 --out {d}/out.yml", "plain"},
      {true, "TurntableWithBadCamera", write_text("camera.yml", "image_width: 64\n"),
       "calibrate turntable --images {d}/images --timestamps {d}/timestamps.txt --camera {d}/camera.yml "
       "--pattern 9x6 --square-mm 25 --out {d}/out.yml",
       "camera.yml"},
      {false, "TurntableTimestampsNameAnAbsentFile",
       write_text("timestamps.txt", Timestamps() + "view_009.png 200000\n"),
       "calibrate turntable --images {d}/images --timestamps {d}/timestamps.txt --camera {d}/camera.yml "
       "--pattern 9x6 --square-mm 25 --out {d}/out.yml",
       "view_009.png"},
      {false, "CheckWithBadRig", write_text("rig.yml", "%YAML:1.0\n---\nimage_width: 64\n"),
       "calibrate check --rig {d}/rig.yml --images {d}/images --timestamps {d}/timestamps.txt --pattern 9x6 "
       "--square-mm 25 --out {d}/out",
       "rig.yml"},
  };
}

// Anything a failed command could have left: its output (every case writes to out*),
// a staging folder or an atomic-write temp file.
std::vector<std::string> Leftovers(const fs::path& d) {
  std::vector<std::string> found;
  for (const auto& entry : fs::recursive_directory_iterator(d)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("out", 0) == 0 || name.find(".partial-") != std::string::npos ||
        name.find(".tmp-") != std::string::npos) {
      found.push_back(fs::relative(entry.path(), d).string());
    }
  }
  return found;
}

// Runs every case (or only the core ones) two at a time, each in its own folder.
void RunCases(bool core_only) {
  testing::ScratchDir scratch;
  std::vector<Case> cases;
  for (Case& c : Cases()) {
    if (c.core || !core_only) cases.push_back(std::move(c));
  }
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < cases.size(); i = next++) {
      const Case& c = cases[i];
      const fs::path d = scratch / c.name;
      MakeInputs(d);
      c.setup(d);
      const auto r = testing::RunCli("-q " + Replace(c.arguments, "{d}", d.string()), d);
      const std::string what = c.name + ": " + r.stderr_text;
      EXPECT_EQ(r.exit_code, 1) << what;
      EXPECT_EQ(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n'), 1) << what;
      EXPECT_EQ(r.stderr_text.rfind("panicle3d: error: ", 0), 0u) << what;
      EXPECT_NE(r.stderr_text.find(c.needle), std::string::npos) << what << "(should name " << c.needle << ")";
      EXPECT_EQ(Leftovers(d), std::vector<std::string>{}) << c.name;
    }
  };
  std::thread other(worker);
  worker();
  other.join();
}

TEST(CliBadInputMatrix, EachKindExitsOneWithOneLineNamingTheCulpritAndLeavesNoOutput) { RunCases(true); }

TEST(CliBadInputMatrix, AllVariants) {
  if (std::getenv("PANICLE3D_FULL_BAD_INPUT_MATRIX") == nullptr) {
    GTEST_SKIP() << "set PANICLE3D_FULL_BAD_INPUT_MATRIX=1 for every variant (about 3 CLI-minutes under ASan)";
  }
  RunCases(false);
}

// The cases above fail for their own reason only if the untouched inputs are good: the
// same files go through `run`.
TEST(CliBadInputControl, TheUntouchedInputsWork) {
  testing::ScratchDir scratch;
  MakeInputs(scratch.path());
  const std::string d = scratch.path().string();
  // `run` reads every input reconstruct does, and the masks.
  const auto r = testing::RunCli("-q " + Replace(kRun, "{d}", d), scratch.path());
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_TRUE(fs::exists(scratch / "out" / "PM.ply"));
}

// --out onto the inputs with --overwrite once replaced the images with the outputs.
TEST(CliBadInputControl, OutputOntoTheInputsLeavesThemIntact) {
  testing::ScratchDir scratch;
  MakeInputs(scratch.path());
  const std::string d = scratch.path().string();
  for (const std::string out : {"{d}/images --overwrite", "{d} --overwrite", "{d}/masks --overwrite"}) {
    const auto r = testing::RunCli("-q " + Replace(Replace(kRun, "{d}/out", out), "{d}", d), scratch.path());
    EXPECT_EQ(r.exit_code, 1) << out << ": " << r.stderr_text;
    for (int i = 0; i < kViews; ++i) {
      EXPECT_TRUE(fs::is_regular_file(scratch / "images" / ViewName(i))) << out;
      EXPECT_TRUE(fs::is_regular_file(scratch / "masks" / ViewName(i))) << out;
    }
    EXPECT_TRUE(fs::is_regular_file(scratch / "rig.yml")) << out;
    EXPECT_FALSE(fs::exists(scratch / "images" / "SRM.ply")) << out;
  }
}

}  // namespace
}  // namespace panicle3d
