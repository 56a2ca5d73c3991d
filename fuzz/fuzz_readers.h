#pragma once
// The readers as the fuzz targets drive them, shared with tests/fuzz_corpus_test.cc so
// the regression corpus is replayed exactly as it was fuzzed. Each function reads one file
// and checks what the reader accepted; malformed input must end in InputError. A
// ReaderBug (or any other exception, or a crash) means the reader is wrong.
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/exif.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/core/rig_io.h"
#include "panicle3d/core/timestamps.h"

namespace panicle3d::fuzz {

class ReaderBug : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

// The CLI prints an InputError after "panicle3d: error: ", so it must be one line.
inline bool IsOneLine(const std::string& message) {
  return !message.empty() && message.find_first_of("\n\r") == std::string::npos;
}

inline void ReadPlyChecked(const std::filesystem::path& path) {
  const PointCloud cloud = ReadPly(path);
  // Every stage reads, filters and re-writes clouds, so an accepted cloud must pass the
  // writer's checks, or the failure would surface later with a confusing message.
  try {
    cloud.Check(path.string());
  } catch (const InputError& e) {
    throw ReaderBug(std::string("ReadPly accepted a cloud that PointCloud::Check rejects: ") + e.what());
  }
}

inline void ReadCameraYmlChecked(const std::filesystem::path& path) { ReadCameraYaml(path); }

inline void ReadRigYmlChecked(const std::filesystem::path& path) {
  const Rig rig = ReadRigYaml(path);
  // Every later stage derives its per-view poses from an accepted rig.
  for (const double theta : {0.0, 90.0, 359.0}) {
    if (!rig.CameraFromPlant(theta).matrix().allFinite()) {
      throw ReaderBug("ReadRigYaml accepted a rig with a non-finite pose");
    }
  }
}

inline void ReadTimestampsChecked(const std::filesystem::path& path) {
  const std::vector<TimedImage> images = ReadTimestamps(path);
  for (std::size_t i = 1; i < images.size(); ++i) {
    if (!(images[i - 1].time_ms < images[i].time_ms)) {
      throw ReaderBug("ReadTimestamps returned times that are not sorted and distinct");
    }
  }
  for (const double speed : {2.0, -0.5}) {
    for (const ViewPose& view : ViewsFromTimestamps(images, speed)) {
      if (!std::isfinite(view.theta_deg)) throw ReaderBug("ViewsFromTimestamps gave a non-finite angle");
    }
  }
}

inline void ReadAnglesChecked(const std::filesystem::path& path) {
  const std::vector<ImageAngle> angles = ReadAnglesFile(path);
  try {
    ViewsFromAngles(angles);
  } catch (const InputError& e) {
    throw ReaderBug(std::string("ViewsFromAngles rejected what ReadAnglesFile accepted: ") + e.what());
  }
}

// A view as every stage decodes it: refused, or BGR of one size at every reduction.
inline void ReadImageChecked(const std::filesystem::path& path) {
  const cv::Mat full = ReadImage(path);
  for (const int reduction : {1, 8}) {
    const cv::Mat image = reduction == 1 ? full : ReadImage(path, reduction);
    if (image.type() != CV_8UC3 || image.size() != ReducedImageSize(full.size(), reduction)) {
      throw ReaderBug("ReadImage returned an image of another type or size than its reduction gives");
    }
  }
}

inline void ReadExifChecked(const std::filesystem::path& path) {
  if (!std::isfinite(ReadExifCaptureTime(path).time_ms)) throw ReaderBug("a non-finite EXIF capture time");
}

}  // namespace panicle3d::fuzz
