#pragma once
// The one place later stages get per-view poses from: an image folder, the rig, and
// exactly one of timestamps.txt, an angles file, or "N views evenly spaced".
#include <filesystem>
#include <string>
#include <vector>

#include "panicle3d/core/rig.h"
#include "panicle3d/core/timestamps.h"

namespace panicle3d {

class OptionSet;

struct ViewSourceOptions {
  std::filesystem::path timestamps;   // --timestamps FILE: theta = omega * (t - t0); "exif": from the images
  std::filesystem::path angles_file;  // --angles-file FILE: theta per image, degrees
  int views_evenly = 0;               // --views-evenly N: 360/N apart in file-name order

  void Declare(OptionSet& set);
  // Exactly one source must be given.
  void Check() const;
};

struct PosedView {
  std::string file_name;             // as in timestamps.txt, e.g. view_000.jpg
  std::filesystem::path image_path;  // images_dir / file_name
  double theta_deg = 0;              // turn angle of the plant
  double time_ms = 0;                // capture time; NaN without timestamps
};

// The capture times of `images` from a timestamps file, or from their EXIF when
// `timestamps` is "exif" (core/exif.h).
std::vector<TimedImage> ReadCaptureTimes(const std::filesystem::path& timestamps,
                                         const std::vector<std::filesystem::path>& images);

// Views in capture (or angle) order. Throws InputError when a listed image is missing,
// an image of the folder is not listed, or the source itself is malformed.
std::vector<PosedView> ResolveViews(const std::filesystem::path& images_dir, const ViewSourceOptions& source,
                                    const Rig& rig);

}  // namespace panicle3d
