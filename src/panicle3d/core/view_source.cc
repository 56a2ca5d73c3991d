#include "panicle3d/core/view_source.h"

#include <map>
#include <set>

#include "panicle3d/core/error.h"
#include "panicle3d/core/exif.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/options.h"
#include "panicle3d/core/timestamps.h"

namespace panicle3d {

void ViewSourceOptions::Declare(OptionSet& set) {
  set.Path("timestamps", &timestamps, PathRole::kInputFile,
           "timestamps.txt: <file> <ms> per image, or exif: the capture times in the images' EXIF")
      .Keyword(kExifTimestamps);
  set.Path("angles_file", &angles_file, PathRole::kInputFile, "<file> <theta deg> per image");
  set.Int("views_evenly", &views_evenly, "N views 360/N apart in file-name order (0: not used)").Min(0);
}

std::vector<TimedImage> ReadCaptureTimes(const std::filesystem::path& timestamps,
                                         const std::vector<std::filesystem::path>& images) {
  return IsExifTimestamps(timestamps) ? ReadExifTimestamps(images) : ReadTimestamps(timestamps);
}

void ViewSourceOptions::Check() const {
  CheckDeclaredRanges(*this);
  const int given = int(!timestamps.empty()) + int(!angles_file.empty()) + int(views_evenly != 0);
  if (given != 1) {
    ThrowOptionError("timestamps",
                     "give exactly one of `timestamps` FILE, `angles_file` FILE or `views_evenly` N "
                     "(got {})",
                     given);
  }
}

std::vector<PosedView> ResolveViews(const std::filesystem::path& images_dir, const ViewSourceOptions& source,
                                    const Rig& rig) {
  source.Check();
  const std::vector<std::filesystem::path> images = ListImages(images_dir);
  std::vector<ViewPose> poses;
  std::string listing;
  if (!source.timestamps.empty()) {
    poses = ViewsFromTimestamps(ReadCaptureTimes(source.timestamps, images), rig.angular_speed_deg_per_s);
    listing = source.timestamps.string();
  } else if (!source.angles_file.empty()) {
    poses = ViewsFromAngles(ReadAnglesFile(source.angles_file));
    listing = source.angles_file.string();
  } else {
    std::vector<std::string> names;
    for (const auto& image : images) names.push_back(image.filename().string());
    poses = ViewsEvenly(names, source.views_evenly);
    listing = "`views_evenly`";
  }
  std::set<std::string> present;
  for (const auto& image : images) present.insert(image.filename().string());
  std::set<std::string> listed;
  std::vector<PosedView> views;
  for (const ViewPose& pose : poses) {
    if (!present.count(pose.file_name)) {
      ThrowInputError("{}: names {}, which is not in {}; fix the list or add the image", listing, pose.file_name,
                      images_dir.string());
    }
    listed.insert(pose.file_name);
    views.push_back({pose.file_name, images_dir / pose.file_name, pose.theta_deg, pose.time_ms});
  }
  for (const std::string& name : present) {
    if (!listed.count(name)) {
      ThrowInputError("{}: image {} has no entry in {}; add its line or move the image away", images_dir.string(), name,
                      listing);
    }
  }
  // Per-view outputs (silhouettes, panicle masks) are named by stem: a.jpg and a.png
  // would write, and vote with, one file.
  std::map<std::string, std::string> by_stem;
  for (const PosedView& view : views) {
    const auto [it, added] = by_stem.emplace(std::filesystem::path(view.file_name).stem().string(), view.file_name);
    if (!added) {
      ThrowInputError("{}: {} and {} share the name {}; keep one file per view", images_dir.string(), it->second,
                      view.file_name, it->first);
    }
  }
  return views;
}

}  // namespace panicle3d
