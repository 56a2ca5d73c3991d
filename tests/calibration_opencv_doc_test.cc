// Real photos: OpenCV's sample chessboard images (left01-14.jpg, 9x6 inner corners) from
// Debian's opencv-doc, which scripts/install-deps.sh installs, against the reference
// intrinsics shipped next to them (left_intrinsics.yml).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "panicle3d/calibration/intrinsics.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/rig_io.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;

const fs::path kDataDir = "/usr/share/doc/opencv-doc/examples/data";

// Copies left01..left14 into dir, decompressing .jpg.gz copies (Debian may compress docs).
int CopySamplePhotos(const fs::path& dir) {
  int copied = 0;
  for (int i = 1; i <= 14; ++i) {
    const std::string name = (i < 10 ? "left0" : "left") + std::to_string(i) + ".jpg";
    if (fs::exists(kDataDir / name)) {
      fs::copy_file(kDataDir / name, dir / name);
      ++copied;
    } else if (fs::exists(kDataDir / (name + ".gz"))) {
      const std::string command =
          "gzip -dc '" + (kDataDir / (name + ".gz")).string() + "' > '" + (dir / name).string() + "'";
      EXPECT_EQ(std::system(command.c_str()), 0) << command;
      ++copied;
    }
  }
  return copied;
}

// The samples' board: 9x6 inner corners of 25 mm squares.
calibration::IntrinsicsOptions SampleBoardOptions(const fs::path& images, const fs::path& out) {
  calibration::IntrinsicsOptions options;
  options.images_dir = images;
  options.pattern.inner_x = 9;
  options.pattern.inner_y = 6;
  options.pattern.square_mm = 25.0;
  options.out = out;
  return options;
}

TEST(CalibrationOpenCvDoc, SampleChessboardPhotosMatchReferenceIntrinsics) {
  ASSERT_TRUE(fs::exists(kDataDir / "left_intrinsics.yml"))
      << "install opencv-doc (scripts/install-deps.sh does) for " << kDataDir / "left_intrinsics.yml";
  testing::ScratchDir scratch;
  const fs::path images = scratch / "images";
  fs::create_directories(images);
  ASSERT_GE(CopySamplePhotos(images), 13);

  const calibration::IntrinsicsOptions options = SampleBoardOptions(images, scratch / "camera.yml");
  const calibration::IntrinsicsResult r = calibration::CalibrateIntrinsics(options);
  const Camera reference = ReadCameraYaml(kDataDir / "left_intrinsics.yml");
  EXPECT_NEAR(r.camera.fx / reference.fx, 1.0, 0.01);
  EXPECT_NEAR(r.camera.fy / reference.fy, 1.0, 0.01);
  EXPECT_NEAR(r.camera.cx, reference.cx, 2.0);
  EXPECT_NEAR(r.camera.cy, reference.cy, 2.0);
  EXPECT_GE(r.used_views, 12);
  EXPECT_LT(r.rms_px, 0.5);
  EXPECT_TRUE(fs::exists(options.out));
  RecordProperty("fx", std::to_string(r.camera.fx));
  std::printf("opencv-doc: fx %.3f (ref %.3f) fy %.3f (ref %.3f) cx %.3f (ref %.3f) cy %.3f (ref %.3f) rms %.3f, "
              "%d of %zu views\n",
              r.camera.fx, reference.fx, r.camera.fy, reference.fy, r.camera.cx, reference.cx, r.camera.cy,
              reference.cy, r.rms_px, r.used_views, r.views.size());
}

// Six copies of one photo: calibrateCamera returns a plausible camera (fx 10 % off on the
// reviewer's run) whose focal length nothing determined; the boards' planes are 0 deg apart.
TEST(CalibrationOpenCvDoc, BoardsNeverTiltedApartAreRejected) {
  ASSERT_TRUE(fs::exists(kDataDir / "left_intrinsics.yml")) << "install opencv-doc (scripts/install-deps.sh does)";
  testing::ScratchDir scratch;
  const fs::path samples = scratch / "samples", images = scratch / "images";
  fs::create_directories(samples);
  fs::create_directories(images);
  ASSERT_GE(CopySamplePhotos(samples), 13);
  for (int i = 0; i < 6; ++i) fs::copy_file(samples / "left01.jpg", images / ("copy" + std::to_string(i) + ".jpg"));
  const calibration::IntrinsicsOptions options = SampleBoardOptions(images, scratch / "camera.yml");
  try {
    calibration::CalibrateIntrinsics(options);
    FAIL() << "six copies of one board accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("same angle"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(options.out));
}

// Through the CLI: a pattern that does not match the board is one line on stderr, exit
// code 1, and no camera.yml.
TEST(CalibrationOpenCvDoc, CliRejectsAWrongPatternWithoutWritingOutput) {
  ASSERT_TRUE(fs::exists(kDataDir / "left_intrinsics.yml")) << "install opencv-doc (scripts/install-deps.sh does)";
  testing::ScratchDir scratch;
  const fs::path images = scratch / "images";
  fs::create_directories(images);
  ASSERT_GE(CopySamplePhotos(images), 13);
  const fs::path out = scratch / "camera.yml";
  auto r = testing::RunCli("-q calibrate intrinsics --images " + images.string() +
                               " --pattern 14x9 --square-mm 25 --out " + out.string(),
                           scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("only 0 of 13"), std::string::npos) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find(" and 8 more"), std::string::npos) << "5 of the 13 failed names: " << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("--pattern"), std::string::npos) << r.stderr_text;
  EXPECT_EQ(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n'), 1) << r.stderr_text;
  EXPECT_FALSE(fs::exists(out));
  r = testing::RunCli("-q calibrate intrinsics --images " + images.string() + " --pattern 9by6 --square-mm 25",
                      scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("--pattern"), std::string::npos) << r.stderr_text;
  r = testing::RunCli("-q calibrate intrinsics --images " + images.string() + " --pattern 9x6 --square-mm 25 --out " +
                          out.string(),
                      scratch.path());
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find("left14.jpg"), std::string::npos);
  EXPECT_TRUE(fs::exists(out));
}

}  // namespace
}  // namespace panicle3d
