#include "panicle3d/core/rig_io.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>

#include <opencv2/core.hpp>
#include <opencv2/core/persistence.hpp>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/yaml_subset.h"

namespace panicle3d {
namespace fs = std::filesystem;

namespace {

// cv::Exception messages span lines and carry source locations; keep the short reason.
std::string OneLine(const cv::Exception& e) {
  std::string reason = e.err.empty() ? e.msg : e.err;
  for (char& c : reason) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!reason.empty() && reason.back() == ' ') reason.pop_back();
  return reason;
}

constexpr std::uintmax_t kMaxYamlBytes = 1 << 20;

// Node accessors of cv::FileNode throw cv::Exception on some malformed trees; those are
// bad input too.
template <typename Read>
auto WithYamlErrors(const std::string& source, Read&& read) {
  try {
    return read();
  } catch (const cv::Exception& e) {
    ThrowInputError("{}: not valid OpenCV YAML ({}); fix the syntax or recreate it", source, OneLine(e));
  }
}

// OpenCV 4 refuses YAML without its "%YAML:1.0" directive, which hand-written files
// usually lack, so the text is read here and the directive supplied when missing.
cv::FileStorage OpenYaml(const fs::path& path) {
  const std::string source = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) ThrowInputError("{}: file not found; check the path", source);
  if (!fs::is_regular_file(path, ec)) ThrowInputError("{}: is not a file; give a .yml file", source);
  // Real files are under 2 KB; the limit keeps a wrong path (an image, a PLY) from being
  // read whole into memory.
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > kMaxYamlBytes) {
    ThrowInputError("{}: {} bytes is far too large for a camera.yml/rig.yml; check the path", source, size);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) ThrowInputError("{}: cannot open the file; check its permissions", source);
  std::ostringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  // OpenCV's parser hangs, recurses without bound or throws std:: exceptions on some
  // malformed text (100000 '[' overflowed the stack; "---=:a" / "dne-" / "}" looped
  // forever, both found by fuzz/fuzz_*_yml): it only sees text of the subset's shape.
  CheckYamlSubset(yaml, source);
  if (yaml.rfind("%YAML", 0) != 0) yaml = "%YAML:1.0\n---\n" + yaml;
  cv::FileStorage storage;
  try {
    storage.open(yaml, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    ThrowInputError("{}: not valid OpenCV YAML ({}); fix the syntax or recreate it", source, OneLine(e));
  } catch (const std::exception& e) {
    // OpenCV 4.6's parser also lets standard exceptions out: a key line " :" after
    // " d:f" ends in std::length_error (found by fuzz/fuzz_camera_yml).
    ThrowInputError("{}: not valid OpenCV YAML (the parser failed: {}); fix the syntax or recreate it", source,
                    e.what());
  }
  if (!storage.isOpened() || !storage.root().isMap()) {
    ThrowInputError("{}: not valid OpenCV YAML (no top-level map of keys); fix the syntax or "
                    "recreate it",
                    source);
  }
  return storage;
}

cv::FileNode RequireKey(const cv::FileStorage& storage, const std::string& key, const std::string& source) {
  cv::FileNode node = storage[key];
  if (node.empty() || node.isNone()) {
    ThrowInputError("{}: missing key '{}'; add it (see docs/formats.md#camera-and-rig-yml)", source, key);
  }
  return node;
}

int ReadInt(const cv::FileStorage& storage, const std::string& key, const std::string& source) {
  const cv::FileNode node = RequireKey(storage, key, source);
  // FileNode's int conversion would silently truncate 6000.5 or turn "abc" into 0.
  if (node.isInt()) return static_cast<int>(node);
  if (node.isReal()) {
    const double value = static_cast<double>(node);
    if (std::isfinite(value) && value == std::floor(value) && std::abs(value) < 1e9) {
      return static_cast<int>(value);
    }
  }
  ThrowInputError("{}: {} must be an integer; fix its value", source, key);
}

double ReadReal(const cv::FileStorage& storage, const std::string& key, const std::string& source) {
  const cv::FileNode node = RequireKey(storage, key, source);
  if (!node.isInt() && !node.isReal()) {
    ThrowInputError("{}: {} must be a number; fix its value", source, key);
  }
  const double value = static_cast<double>(node);
  if (!std::isfinite(value)) {
    ThrowInputError("{}: {} is not finite ({}); fix its value", source, key, value);
  }
  return value;
}

// The matrices of camera.yml and rig.yml are at most 3x3, so no real file needs more.
constexpr int kMaxMatrixSide = 16;

// Parsed here rather than with `node >> cv::Mat`: OpenCV allocates rows x cols before it
// looks at the data, so a damaged "rows: 2000000000" would ask for gigabytes.
cv::Mat ReadMatrix(const cv::FileStorage& storage, const std::string& key, const std::string& source) {
  const cv::FileNode node = RequireKey(storage, key, source);
  if (!node.isMap()) {
    ThrowInputError("{}: {} is not an !!opencv-matrix {{rows, cols, dt, data}}; fix it", source, key);
  }
  int size[2] = {0, 0};
  const char* size_keys[2] = {"rows", "cols"};
  for (int i = 0; i < 2; ++i) {
    const cv::FileNode n = node[size_keys[i]];
    if (!n.isInt() || static_cast<int>(n) < 1 || static_cast<int>(n) > kMaxMatrixSide) {
      ThrowInputError("{}: {} needs '{}' as an integer from 1 to {}; fix it", source, key, size_keys[i],
                      kMaxMatrixSide);
    }
    size[i] = static_cast<int>(n);
  }
  const cv::FileNode dt = node["dt"];
  const std::string type = dt.isString() ? static_cast<std::string>(dt) : std::string();
  // OpenCV's single-channel element codes; "3d" and the like are multi-channel.
  if (type.size() != 1 || std::string("ucwsifdh").find(type[0]) == std::string::npos) {
    ThrowInputError("{}: {} needs a one-channel 'dt' such as d or f; fix it", source, key);
  }
  const cv::FileNode data = node["data"];
  const std::size_t count = static_cast<std::size_t>(size[0]) * static_cast<std::size_t>(size[1]);
  if (!data.isSeq() || data.size() != count) {
    ThrowInputError("{}: {} needs 'data' as a list of rows x cols = {} numbers; fix it", source, key, count);
  }
  cv::Mat matrix(size[0], size[1], CV_64F);
  auto* out = matrix.ptr<double>();
  std::size_t i = 0;
  for (const cv::FileNode& value : data) {
    if (!value.isInt() && !value.isReal()) {
      ThrowInputError("{}: {} data entry {} is not a number; fix it", source, key, i + 1);
    }
    out[i] = static_cast<double>(value);
    if (!std::isfinite(out[i])) {
      ThrowInputError("{}: {} contains a non-finite value; fix it or recalibrate", source, key);
    }
    ++i;
  }
  return matrix;
}

void RequireSize(const cv::Mat& matrix, int rows, int cols, const std::string& key, const std::string& source) {
  if (matrix.rows != rows || matrix.cols != cols) {
    ThrowInputError("{}: {} must be {}x{}, got {}x{}; fix it", source, key, rows, cols, matrix.rows, matrix.cols);
  }
}

Camera ReadCamera(const cv::FileStorage& storage, const std::string& source) {
  Camera camera;
  camera.width = ReadInt(storage, "image_width", source);
  camera.height = ReadInt(storage, "image_height", source);

  const cv::Mat k = ReadMatrix(storage, "camera_matrix", source);
  RequireSize(k, 3, 3, "camera_matrix", source);
  // Camera has no skew term, so a skewed matrix cannot be represented faithfully.
  if (k.at<double>(0, 1) != 0) {
    ThrowInputError("{}: camera_matrix has non-zero skew ({}); panicle3d needs "
                    "[fx 0 cx; 0 fy cy; 0 0 1], recalibrate without skew",
                    source, k.at<double>(0, 1));
  }
  if (k.at<double>(1, 0) != 0 || k.at<double>(2, 0) != 0 || k.at<double>(2, 1) != 0 || k.at<double>(2, 2) != 1) {
    ThrowInputError("{}: camera_matrix is not of the form [fx 0 cx; 0 fy cy; 0 0 1]; fix it or "
                    "recalibrate",
                    source);
  }
  camera.fx = k.at<double>(0, 0);
  camera.cx = k.at<double>(0, 2);
  camera.fy = k.at<double>(1, 1);
  camera.cy = k.at<double>(1, 2);

  const cv::Mat d = ReadMatrix(storage, "distortion_coefficients", source);
  const int count = static_cast<int>(d.total());
  if ((d.rows != 1 && d.cols != 1) || (count != 4 && count != 5)) {
    ThrowInputError("{}: distortion_coefficients must be 1x4 or 1x5 (k1 k2 p1 p2 [k3]), got {}x{}; "
                    "recalibrate without the rational/thin-prism/tilted models",
                    source, d.rows, d.cols);
  }
  const double* c = d.ptr<double>();  // continuous: freshly converted
  camera.k1 = c[0];
  camera.k2 = c[1];
  camera.p1 = c[2];
  camera.p2 = c[3];
  camera.k3 = count == 5 ? c[4] : 0.0;

  const cv::FileNode rms = storage["rms_reprojection_error_px"];
  if (!rms.empty() && !rms.isNone()) ReadReal(storage, "rms_reprojection_error_px", source);

  camera.Check(source);
  return camera;
}

Rig ReadRig(const cv::FileStorage& storage, const std::string& source) {
  Rig rig;
  rig.camera = ReadCamera(storage, source);
  const cv::Mat r = ReadMatrix(storage, "R_camera_from_world", source);
  RequireSize(r, 3, 3, "R_camera_from_world", source);
  cv::Mat t = ReadMatrix(storage, "t_camera_from_world_mm", source);
  if (t.rows == 1 && t.cols == 3) t = t.t();  // a row vector is an obvious, harmless variant
  RequireSize(t, 3, 1, "t_camera_from_world_mm", source);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) rig.R_camera_from_world(i, j) = r.at<double>(i, j);
    rig.t_camera_from_world_mm(i) = t.at<double>(i, 0);
  }
  rig.angular_speed_deg_per_s = ReadReal(storage, "angular_speed_deg_per_s", source);
  rig.Check(source);
  return rig;
}

cv::FileStorage OpenYamlForWriting() {
  return cv::FileStorage(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
}

void WriteCamera(cv::FileStorage& storage, const Camera& camera) {
  storage << "image_width" << camera.width;
  storage << "image_height" << camera.height;
  const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  storage << "camera_matrix" << cv::Mat(k);
  const cv::Matx<double, 1, 5> d(camera.k1, camera.k2, camera.p1, camera.p2, camera.k3);
  storage << "distortion_coefficients" << cv::Mat(d);
}

// Serialised in memory and written with WriteBytesAtomically: FileStorage picks its format
// from the file name, which a temp name would not carry.
void Finish(cv::FileStorage& storage, const fs::path& path) {
  WriteBytesAtomically(path, storage.releaseAndGetString());
}

}  // namespace

Camera ReadCameraYaml(const fs::path& path) {
  const cv::FileStorage storage = OpenYaml(path);
  return WithYamlErrors(path.string(), [&] { return ReadCamera(storage, path.string()); });
}

void WriteCameraYaml(const fs::path& path, const Camera& camera, std::optional<double> rms_reprojection_error_px) {
  camera.Check(path.string());
  if (rms_reprojection_error_px && !(*rms_reprojection_error_px >= 0 && std::isfinite(*rms_reprojection_error_px))) {
    ThrowInputError("{}: rms_reprojection_error_px {} must be finite and non-negative", path.string(),
                    *rms_reprojection_error_px);
  }
  cv::FileStorage storage = OpenYamlForWriting();
  WriteCamera(storage, camera);
  if (rms_reprojection_error_px) storage << "rms_reprojection_error_px" << *rms_reprojection_error_px;
  Finish(storage, path);
}

Rig ReadRigYaml(const fs::path& path) {
  const std::string source = path.string();
  const cv::FileStorage storage = OpenYaml(path);
  return WithYamlErrors(source, [&] { return ReadRig(storage, source); });
}

void WriteRigYaml(const fs::path& path, const Rig& rig) {
  rig.Check(path.string());
  cv::FileStorage storage = OpenYamlForWriting();
  WriteCamera(storage, rig.camera);
  cv::Matx33d r;
  cv::Matx31d t;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = rig.R_camera_from_world(i, j);
    t(i) = rig.t_camera_from_world_mm(i);
  }
  storage << "R_camera_from_world" << cv::Mat(r);
  storage << "t_camera_from_world_mm" << cv::Mat(t);
  storage << "angular_speed_deg_per_s" << rig.angular_speed_deg_per_s;
  Finish(storage, path);
}

}  // namespace panicle3d
