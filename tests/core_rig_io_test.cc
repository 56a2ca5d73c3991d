#include "panicle3d/core/rig_io.h"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "panicle3d/core/error.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;

class CoreRigIoTest : public testing::ScratchTest {
 protected:
  static Camera SampleCamera() {
    Camera camera;
    camera.width = 6000;
    camera.height = 4000;
    camera.fx = 10000.0 / 3.0;  // no short decimal: exercises the 17-digit round trip
    camera.fy = 3333.3333333333339;
    camera.cx = 2999.5 + 1e-9;
    camera.cy = 1999.5 - M_PI * 1e-7;
    camera.k1 = -0.1234567890123456789;
    camera.k2 = 1e-17;
    camera.p1 = -2.5e-300;
    camera.p2 = 0.0;
    camera.k3 = std::nextafter(0.5, 1.0);
    return camera;
  }

  static void ExpectSameCamera(const Camera& a, const Camera& b) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.fx, b.fx);
    EXPECT_EQ(a.fy, b.fy);
    EXPECT_EQ(a.cx, b.cx);
    EXPECT_EQ(a.cy, b.cy);
    EXPECT_EQ(a.k1, b.k1);
    EXPECT_EQ(a.k2, b.k2);
    EXPECT_EQ(a.p1, b.p1);
    EXPECT_EQ(a.p2, b.p2);
    EXPECT_EQ(a.k3, b.k3);
  }

  // A valid camera.yml with `key`'s line replaced by `replacement` (or removed when empty).
  static std::string CameraText(const std::string& key = "", const std::string& replacement = "") {
    const std::pair<std::string, std::string> lines[] = {
        {"image_width", "image_width: 600"},
        {"image_height", "image_height: 400"},
        {"camera_matrix",
         "camera_matrix: !!opencv-matrix {rows: 3, cols: 3, dt: d, data: [500, 0, 300, 0, 510, 200, 0, 0, 1]}"},
        {"distortion_coefficients",
         "distortion_coefficients: !!opencv-matrix {rows: 1, cols: 5, dt: d, data: [0.1, -0.2, 0.001, 0.002, 0.03]}"},
    };
    std::string text = "%YAML:1.0\n---\n";
    for (const auto& [name, line] : lines) {
      if (name == key) {
        if (!replacement.empty()) text += replacement + "\n";
      } else {
        text += line + "\n";
      }
    }
    return text;
  }

  static std::string RigText(const std::string& key = "", const std::string& replacement = "") {
    const std::pair<std::string, std::string> lines[] = {
        {"R_camera_from_world",
         "R_camera_from_world: !!opencv-matrix {rows: 3, cols: 3, dt: d, data: [0, 1, 0, 0, 0, -1, -1, 0, 0]}"},
        {"t_camera_from_world_mm",
         "t_camera_from_world_mm: !!opencv-matrix {rows: 3, cols: 1, dt: d, data: [0, 500, 1500]}"},
        {"angular_speed_deg_per_s", "angular_speed_deg_per_s: -2.0"},
    };
    std::string text = CameraText(key, replacement);
    for (const auto& [name, line] : lines) {
      if (name == key) {
        if (!replacement.empty()) text += replacement + "\n";
      } else {
        text += line + "\n";
      }
    }
    return text;
  }

  // Expects an InputError naming the file and containing `needle`, on one line.
  template <typename Read>
  void ExpectError(Read read, const std::string& text, const std::string& needle) {
    const fs::path path = WriteText("bad.yml", text);
    try {
      read(path);
      ADD_FAILURE() << "expected InputError containing '" << needle << "' for:\n" << text;
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("bad.yml"), std::string::npos) << message;
      EXPECT_NE(message.find(needle), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
  void ExpectCameraError(const std::string& text, const std::string& needle) {
    ExpectError([](const fs::path& p) { return ReadCameraYaml(p); }, text, needle);
  }
  void ExpectRigError(const std::string& text, const std::string& needle) {
    ExpectError([](const fs::path& p) { return ReadRigYaml(p); }, text, needle);
  }
};

TEST_F(CoreRigIoTest, CameraRoundTripIsBitExact) {
  const fs::path path = dir_ / "camera.yml";
  const Camera camera = SampleCamera();
  WriteCameraYaml(path, camera, 0.21);
  ExpectSameCamera(ReadCameraYaml(path), camera);
  const std::string text = Slurp(path);
  EXPECT_EQ(text.rfind("%YAML:1.0\n", 0), 0u) << text;
  EXPECT_NE(text.find("image_width: 6000\n"), std::string::npos) << text;
  EXPECT_NE(text.find("rms_reprojection_error_px: 2.0999999999999999e-01"), std::string::npos) << text;
  EXPECT_NE(text.find("camera_matrix: !!opencv-matrix"), std::string::npos) << text;
  EXPECT_NE(text.find("cols: 5"), std::string::npos) << text;
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().filename(), "camera.yml");  // no temp file left
  }
}

TEST_F(CoreRigIoTest, CameraWithoutRmsOmitsTheKey) {
  const fs::path path = dir_ / "camera.yml";
  WriteCameraYaml(path, SampleCamera());
  EXPECT_EQ(Slurp(path).find("rms_reprojection_error_px"), std::string::npos);
  ExpectSameCamera(ReadCameraYaml(path), SampleCamera());
}

TEST_F(CoreRigIoTest, RigRoundTripIsBitExact) {
  Rig rig;
  rig.camera = SampleCamera();
  rig.R_camera_from_world = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  rig.t_camera_from_world_mm = Eigen::Vector3d(1.0 / 7.0, -512.25, 1234.5678901234567);
  rig.angular_speed_deg_per_s = -2.0000000000000004;
  const fs::path path = dir_ / "rig.yml";
  WriteRigYaml(path, rig);
  const Rig back = ReadRigYaml(path);
  ExpectSameCamera(back.camera, rig.camera);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) EXPECT_EQ(back.R_camera_from_world(i, j), rig.R_camera_from_world(i, j));
    EXPECT_EQ(back.t_camera_from_world_mm(i), rig.t_camera_from_world_mm(i));
  }
  EXPECT_EQ(back.angular_speed_deg_per_s, rig.angular_speed_deg_per_s);
  // A rig.yml is also a valid camera.yml.
  ExpectSameCamera(ReadCameraYaml(path), rig.camera);
}

TEST_F(CoreRigIoTest, ReadsHandWrittenFilesWithoutYamlDirective) {
  const std::string text = CameraText().substr(std::string("%YAML:1.0\n---\n").size());
  const Camera camera = ReadCameraYaml(WriteText("camera.yml", "# written by hand\n" + text));
  EXPECT_EQ(camera.width, 600);
  EXPECT_EQ(camera.height, 400);
  EXPECT_EQ(camera.fx, 500);
  EXPECT_EQ(camera.fy, 510);
  EXPECT_EQ(camera.cx, 300);
  EXPECT_EQ(camera.cy, 200);
  EXPECT_EQ(camera.k1, 0.1);
  EXPECT_EQ(camera.k2, -0.2);
  EXPECT_EQ(camera.p1, 0.001);
  EXPECT_EQ(camera.p2, 0.002);
  EXPECT_EQ(camera.k3, 0.03);
}

TEST_F(CoreRigIoTest, FourDistortionCoefficientsMeanK3Zero) {
  const Camera camera = ReadCameraYaml(
      WriteText("camera.yml", CameraText("distortion_coefficients",
                                         "distortion_coefficients: !!opencv-matrix {rows: 4, cols: 1, dt: d, "
                                         "data: [0.1, -0.2, 0.001, 0.002]}")));
  EXPECT_EQ(camera.k1, 0.1);
  EXPECT_EQ(camera.p2, 0.002);
  EXPECT_EQ(camera.k3, 0.0);
}

TEST_F(CoreRigIoTest, ReadsRigFile) {
  const Rig rig = ReadRigYaml(WriteText("rig.yml", RigText()));
  EXPECT_EQ(rig.R_camera_from_world(1, 2), -1.0);
  EXPECT_EQ(rig.R_camera_from_world(2, 0), -1.0);
  EXPECT_EQ(rig.t_camera_from_world_mm, Eigen::Vector3d(0, 500, 1500));
  EXPECT_EQ(rig.angular_speed_deg_per_s, -2.0);
}

TEST_F(CoreRigIoTest, MissingFileIsInputError) {
  try {
    ReadCameraYaml(dir_ / "absent.yml");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.yml: file not found"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadRigYaml(dir_ / "absent.yml"), InputError);
}

TEST_F(CoreRigIoTest, UnparsableYamlIsOneLineInputError) {
  ExpectCameraError("%YAML:1.0\n---\nimage_width: [1, 2\n", "line 4: file ends inside [ ]");
  ExpectCameraError("image_width: {a: \n  - : ]]\n", "line 2: unexpected '-' where a value belongs");
  // The subset is documented in the repository, and the message says where.
  ExpectRigError("a: [1, 2\n", "(see docs/formats.md#yaml-subset)");
}

TEST_F(CoreRigIoTest, MissingKeysAreNamed) {
  for (const char* key : {"image_width", "image_height", "camera_matrix", "distortion_coefficients"}) {
    ExpectCameraError(CameraText(key), std::string("missing key '") + key + "'");
  }
  for (const char* key : {"R_camera_from_world", "t_camera_from_world_mm", "angular_speed_deg_per_s"}) {
    ExpectRigError(RigText(key), std::string("missing key '") + key + "'");
  }
  ExpectCameraError(CameraText("image_width"), "add it (see docs/formats.md#camera-and-rig-yml)");
  ExpectRigError(RigText("angular_speed_deg_per_s"), "add it (see docs/formats.md#camera-and-rig-yml)");
}

TEST_F(CoreRigIoTest, WrongMatrixSizesAreNamed) {
  ExpectCameraError(CameraText("camera_matrix", "camera_matrix: !!opencv-matrix {rows: 2, cols: 3, dt: d, "
                                                "data: [500, 0, 300, 0, 510, 200]}"),
                    "camera_matrix must be 3x3, got 2x3");
  ExpectRigError(RigText("t_camera_from_world_mm",
                         "t_camera_from_world_mm: !!opencv-matrix {rows: 2, cols: 1, dt: d, data: [1, 2]}"),
                 "t_camera_from_world_mm must be 3x1, got 2x1");
  ExpectRigError(RigText("R_camera_from_world",
                         "R_camera_from_world: !!opencv-matrix {rows: 1, cols: 3, dt: d, data: [1, 0, 0]}"),
                 "R_camera_from_world must be 3x3, got 1x3");
}

TEST_F(CoreRigIoTest, CameraMatrixMustHaveTheStandardForm) {
  ExpectCameraError(CameraText("camera_matrix", "camera_matrix: !!opencv-matrix {rows: 3, cols: 3, dt: d, "
                                                "data: [500, 0.5, 300, 0, 510, 200, 0, 0, 1]}"),
                    "non-zero skew");
  ExpectCameraError(CameraText("camera_matrix", "camera_matrix: !!opencv-matrix {rows: 3, cols: 3, dt: d, "
                                                "data: [500, 0, 300, 0, 510, 200, 0, 0, 2]}"),
                    "not of the form");
  ExpectCameraError(CameraText("camera_matrix", "camera_matrix: [500, 0, 300, 0, 510, 200, 0, 0, 1]"),
                    "camera_matrix is not an !!opencv-matrix");
}

TEST_F(CoreRigIoTest, UnsupportedDistortionModelsAreRejected) {
  for (int count : {3, 8, 12, 14}) {
    std::string data;
    for (int i = 0; i < count; ++i) data += (i ? ", " : "") + std::string("0.01");
    ExpectCameraError(CameraText("distortion_coefficients",
                                 "distortion_coefficients: !!opencv-matrix {rows: 1, cols: " + std::to_string(count) +
                                     ", dt: d, data: [" + data + "]}"),
                      "got 1x" + std::to_string(count));
  }
}

TEST_F(CoreRigIoTest, NonFiniteValuesAreRejected) {
  ExpectCameraError(CameraText("camera_matrix", "camera_matrix: !!opencv-matrix {rows: 3, cols: 3, dt: d, "
                                                "data: [.nan, 0, 300, 0, 510, 200, 0, 0, 1]}"),
                    "camera_matrix contains a non-finite value");
  ExpectCameraError(CameraText("distortion_coefficients",
                               "distortion_coefficients: !!opencv-matrix {rows: 1, cols: 5, dt: d, "
                               "data: [0, .inf, 0, 0, 0]}"),
                    "distortion_coefficients contains a non-finite value");
  ExpectRigError(RigText("angular_speed_deg_per_s", "angular_speed_deg_per_s: .nan"),
                 "angular_speed_deg_per_s is not finite");
}

TEST_F(CoreRigIoTest, NonIntegerSizesAreRejected) {
  ExpectCameraError(CameraText("image_width", "image_width: 600.5"), "image_width must be an integer");
  ExpectCameraError(CameraText("image_height", "image_height: tall"), "image_height must be an integer");
}

TEST_F(CoreRigIoTest, CameraAndRigChecksApply) {
  ExpectCameraError(CameraText("camera_matrix", "camera_matrix: !!opencv-matrix {rows: 3, cols: 3, dt: d, "
                                                "data: [-500, 0, 300, 0, 510, 200, 0, 0, 1]}"),
                    "focal lengths");
  ExpectCameraError(CameraText("image_width", "image_width: 0"), "image size 0x400");
  ExpectRigError(RigText("R_camera_from_world", "R_camera_from_world: !!opencv-matrix {rows: 3, cols: 3, dt: d, "
                                                "data: [1, 0, 0, 0, 1, 0, 0, 0, 2]}"),
                 "not a rotation matrix");
}

// Found by fuzz/fuzz_camera_yml: "rows:w3" left rows unset and OpenCV's own matrix reader
// asked for 48 GB; absurd sizes are now refused before anything is allocated.
TEST_F(CoreRigIoTest, MatrixHeadersAreCheckedBeforeAllocating) {
  const std::string k =
      "camera_matrix: !!opencv-matrix {rows: 3, cols: 3, dt: d, data: [500, 0, 300, 0, 510, 200, 0, 0, 1]}";
  auto with = [&](const std::string& from, const std::string& to) {
    std::string line = k;
    line.replace(line.find(from), from.size(), to);
    return CameraText("camera_matrix", line);
  };
  ExpectCameraError(with("rows: 3", "rows: 2000000000"), "camera_matrix needs 'rows' as an integer from 1 to 16");
  ExpectCameraError(with("cols: 3", "cols: -3"), "needs 'cols'");
  ExpectCameraError(with("rows: 3, ", ""), "needs 'rows'");
  ExpectCameraError(with("dt: d", "dt: \"3d\""), "one-channel 'dt'");
  ExpectCameraError(with("dt: d", "dt: [d]"), "one-channel 'dt'");
  ExpectCameraError(with(", 0, 0, 1]", ", 0, 0]"), "'data' as a list of rows x cols = 9 numbers");
  ExpectCameraError(with("200, 0", "200, \"x\""), "camera_matrix data entry 7 is not a number");
  // What OpenCV and docs/formats.md write (block style, dt f or d) is still read.
  const fs::path ok = WriteText("ok.yml", with("dt: d", "dt: f"));
  EXPECT_EQ(ReadCameraYaml(ok).fx, 500);
}

// Found by fuzz/fuzz_camera_yml and fuzz_rig_yml: OpenCV 4.6's YAML parser throws
// std::length_error (not cv::Exception) on an empty key after a deeper-indented one.
TEST_F(CoreRigIoTest, ParserFailuresOutsideCvExceptionAreInputErrors) {
  ExpectCameraError(" d:f\n :", "line 1: indented line outside a block");
  ExpectRigError("camera_matrix: !!opencv-matrix\n d:f\n :", "line 2: put a space after 'd:'");
}

// OpenCV's parser overflowed the stack on 100000 nested '[' (tried by hand on fuzz_camera_yml,
// whose -max_len=8192 inputs cannot nest that deep).
TEST_F(CoreRigIoTest, DeepNestingIsRefusedBeforeParsing) {
  ExpectCameraError("image_width: " + std::string(100000, '['), "line 1: [ ] / { } nested too deep");
  ExpectRigError("a: " + std::string(50000, '{') + "\n", "line 1: expected a matrix field name");
  ExpectRigError("a: {b: [[1]]}\n", "line 1: [ ] / { } nested too deep");
  // Brackets inside quotes and comments do not count.
  const fs::path path = WriteText("quoted.yml", CameraText() + "note: \"" + std::string(100, '[') + "\"\n# " +
                                                    std::string(100, '{') + "\n");
  EXPECT_EQ(ReadCameraYaml(path).width, 600);
}

// Found by fuzz/fuzz_rig_yml: OpenCV 4.6's parser never returns on this input.
TEST_F(CoreRigIoTest, ContentAfterTheDocumentMarkerIsRefusedBeforeParsing) {
  ExpectRigError("%YAML:1.\n---=:a\ndne-\n}", "line 2: content after '---'");
  ExpectCameraError(CameraText() + "--- =:a\ndne-\n}", "line 7: '---' may only start the file");
  ExpectCameraError("---\n--- =:a\ndne-\n}", "line 2: '---' may only start the file");
  ExpectCameraError("--- =:a\ndne-\n}", "line 1: content after '---'");
  // "---" alone, with spaces or a comment, is what OpenCV writes and reads.
  std::string text = CameraText();
  text.replace(text.find("---\n"), 4, "---   # document\n");
  EXPECT_EQ(ReadCameraYaml(WriteText("ok.yml", text)).width, 600);
}

// The subset check (core/yaml_subset.h) stands between the file and OpenCV's parser.
TEST_F(CoreRigIoTest, TextOutsideTheYamlSubsetIsRefusedWithItsLine) {
  const std::string good = CameraText();  // 6 lines: directive, marker, 4 keys
  const std::pair<std::string, std::string> cases[] = {
      {"\tfoo: 1\n", "line 7: unexpected '\\t (tab; indent with spaces)'"},
      {"image_width: 700\n", "line 7: key 'image_width' appears twice"},
      {"extra:\n  - - 1\n", "line 8: unexpected '-' where a value belongs"},
      {"extra:\n  -1\n", "line 8: put a space after '-'"},
      {"extra: &anchor 1\n", "line 7: unexpected '&' where a value belongs"},
      {"extra: *anchor\n", "line 7: unexpected '*'"},
      {"extra: |\n  text\n", "line 7: unexpected '|'"},
      {"? complex\n", "line 7: unexpected '?'"},
      {"extra: - 1\n", "line 7: unexpected '-' where a value belongs"},
      {"extra: [1, 2,]\n", "line 7: unexpected ']' where a value belongs"},
      {"extra: [1, 2] 3\n", "line 7: unexpected '3' after the value"},
      {"extra: [a b]\n", "line 7: expected ',' or ']'"},
      {"extra: a: b\n", "line 7: unexpected ':' after the value"},
      {"extra: \"a\\\"b\"\n", "line 7: quoted text holds"},
      {"extra: [1,\nnext: 2]\n", "line 8: unclosed [ or { on an earlier line"},
      {"%YAML:1.0\n", "line 7: only a first-line %YAML directive"},
      {"extra:1\n", "line 7: put a space after 'extra:'"},
      {"m: !!opencv-matrix\n  rows:\n", "line 8: 'rows' has no value"},
      {"m: !!opencv-matrix [1]\n", "line 7: after !!opencv-matrix give {rows, cols, dt, data}"},
      {std::string("extra: \x01\n"), "line 7: unexpected '\\x01'"},
  };
  for (const auto& [tail, needle] : cases) ExpectCameraError(good + tail, needle);
}

TEST_F(CoreRigIoTest, TheYamlSubsetCoversWhatOpenCvAndPeopleWrite) {
  // OpenCV's own block style with data wrapped over lines, as calibrate writes it.
  const fs::path written = dir_ / "written.yml";
  WriteCameraYaml(written, SampleCamera(), 0.25);
  ExpectSameCamera(ReadCameraYaml(written), SampleCamera());
  // Hand-written: no directive, comments everywhere, CRLF line ends, quoted strings,
  // blank lines inside a block matrix, a flow map over several lines.
  const std::string hand = "# camera of booth 2\r\n"
                           "image_width: 600   # px\r\n"
                           "image_height: 400\r\n"
                           "operator: 'J. Doe'\r\n"
                           "note: \"re-calibrated [after] the lens swap\"\r\n"
                           "camera_matrix: !!opencv-matrix\r\n"
                           "   rows: 3\r\n"
                           "\r\n"
                           "   cols: 3   # 3x3\r\n"
                           "   dt: d\r\n"
                           "   data: [ 500., 0., 300.,   # row 1\r\n"
                           "       0., 510., 200.,\r\n"
                           "       0., 0., 1. ]\r\n"
                           "distortion_coefficients: !!opencv-matrix {rows: 1, cols: 5,\r\n"
                           "    dt: d, data: [0.1, -0.2, 1e-3, +2e-3, 0.03]}\r\n"
                           // What calibrate writes after the camera: OpenCV's block sequence of maps.
                           "views_used: 2\r\n"
                           "per_view_errors:\r\n"
                           "   -\r\n"
                           "      image: view_000.png\r\n"
                           "      rms_px: 6.9e-02\r\n"
                           "   -\r\n"
                           "      image: \"view 001.png\"\r\n"
                           "      reason: no 9x6 chessboard found (ok)   # unquoted, as OpenCV writes it\r\n"
                           "   - 7\r\n";
  const Camera camera = ReadCameraYaml(WriteText("hand.yml", hand));
  EXPECT_EQ(camera.fy, 510);
  EXPECT_EQ(camera.p2, 0.002);
}

TEST_F(CoreRigIoTest, HugeFileIsRefusedWithoutReadingIt) {
  ExpectCameraError(CameraText("image_width") + "# " + std::string(2 << 20, 'x') + "\n", "far too large");
}

TEST_F(CoreRigIoTest, WritersRejectInvalidValuesAndWriteNothing) {
  Camera camera = SampleCamera();
  camera.fx = std::nan("");
  EXPECT_THROW(WriteCameraYaml(dir_ / "c.yml", camera), InputError);
  EXPECT_THROW(WriteCameraYaml(dir_ / "c.yml", SampleCamera(), -1.0), InputError);
  Rig rig;
  rig.camera = SampleCamera();
  rig.R_camera_from_world(0, 0) = 2;
  EXPECT_THROW(WriteRigYaml(dir_ / "r.yml", rig), InputError);
  EXPECT_TRUE(fs::is_empty(dir_));
}

}  // namespace
}  // namespace panicle3d
