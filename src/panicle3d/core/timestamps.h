#pragma once
// The per-view turn angles of an image sequence (docs/formats.md#image-sequences): from
// timestamps.txt and the rig's angular speed, from an --angles-file, or spaced evenly.
#include <filesystem>
#include <string>
#include <vector>

namespace panicle3d {

struct TimedImage {
  std::string file_name;
  double time_ms;
};

// Lines "<file name> <capture time in ms>" in any order; '#' starts a comment (also after
// data); blank lines are skipped. Returned sorted by time. Throws InputError for a missing
// file, a line without exactly two fields, a non-numeric or non-finite time or one beyond
// +-1e15 ms, a file name or a time given twice, or no entries at all.
std::vector<TimedImage> ReadTimestamps(const std::filesystem::path& path);
// Writes atomically, times as integers when they are integral (e.g. "IMG_0001.jpg 2000").
// File names must be non-empty without whitespace or '#', and unique, so the file reads back.
void WriteTimestamps(const std::filesystem::path& path, const std::vector<TimedImage>& images);

struct ImageAngle {
  std::string file_name;
  double theta_deg;
};

// Lines "<file name> <theta in degrees>", same syntax and checks as ReadTimestamps except
// that equal angles are allowed and any finite angle is; returned in file order.
std::vector<ImageAngle> ReadAnglesFile(const std::filesystem::path& path);

struct ViewPose {
  std::string file_name;
  double theta_deg;
  double time_ms;  // NaN when unknown
};

// theta = omega * (t - t_first) / 1000, ordered by time. Throws InputError if `images` is
// empty, omega is zero or not finite (all views would coincide), or an angle overflows.
std::vector<ViewPose> ViewsFromTimestamps(const std::vector<TimedImage>& images, double angular_speed_deg_per_s);
// Ordered by theta (stable for equal angles); time_ms is NaN.
std::vector<ViewPose> ViewsFromAngles(const std::vector<ImageAngle>& angles);
// Sorted by file name, view i at 360 * i / n degrees. Throws InputError unless n equals
// the number of (distinct) file names.
std::vector<ViewPose> ViewsEvenly(std::vector<std::string> file_names, int n);

}  // namespace panicle3d
