#include "panicle3d/core/timestamps.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string_view>
#include <system_error>
#include <unordered_map>

#include <fmt/format.h>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"
#include "panicle3d/core/rig.h"

namespace panicle3d {
namespace fs = std::filesystem;

namespace {

struct Entry {
  std::string file_name;
  double value;
  int line;
};

bool ParseFiniteNumber(std::string_view token, double& value) {
  if (!token.empty() && token[0] == '+') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  return result.ec == std::errc() && result.ptr == end && std::isfinite(value);
}

// Shared parser of the two "<file name> <number>" formats; `what` names the number in
// messages ("time in ms", "angle in degrees").
std::vector<Entry> ReadNameValueFile(const fs::path& path, const char* what) {
  const std::string source = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) ThrowInputError("{}: file not found; check the path", source);
  if (!fs::is_regular_file(path, ec)) ThrowInputError("{}: is not a file; give a text file", source);
  // ~40 bytes a line: 16 MiB is 400 000 images. Beyond that it is the wrong file (an image,
  // a video) and would be read line by line into memory.
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > (16u << 20)) {
    ThrowInputError("{}: {} bytes is far too large for a list of images; check the path", source, size);
  }
  std::ifstream in(path);
  if (!in.is_open()) ThrowInputError("{}: cannot open the file; check its permissions", source);

  std::vector<Entry> entries;
  std::unordered_map<std::string, int> line_of_name;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::vector<std::string_view> tokens;
    const std::string_view view(line);
    std::size_t i = 0;
    while (i < view.size()) {
      while (i < view.size() && std::isspace(static_cast<unsigned char>(view[i]))) ++i;
      const std::size_t start = i;
      while (i < view.size() && !std::isspace(static_cast<unsigned char>(view[i]))) ++i;
      if (i > start) tokens.push_back(view.substr(start, i - start));
    }
    if (tokens.empty()) continue;
    if (tokens.size() != 2) {
      ThrowInputError("{}: line {} has {} fields; expected '<file name> <{}>' (file names cannot "
                      "contain spaces)",
                      source, line_number, tokens.size(), what);
    }
    double value = 0;
    if (!ParseFiniteNumber(tokens[1], value)) {
      ThrowInputError("{}: line {}: '{}' is not a finite number; give the {}", source, line_number,
                      tokens[1].substr(0, 40), what);
    }
    std::string name(tokens[0]);
    const auto [it, inserted] = line_of_name.emplace(name, line_number);
    if (!inserted) {
      ThrowInputError("{}: line {}: '{}' is already listed on line {}; keep one line per image", source, line_number,
                      name, it->second);
    }
    entries.push_back({std::move(name), value, line_number});
  }
  if (in.bad()) ThrowInputError("{}: read error; check the file", source);
  if (entries.empty()) {
    ThrowInputError("{}: lists no images; add one '<file name> <{}>' line per image", source, what);
  }
  return entries;
}

}  // namespace

// Today's Unix time is about 1.8e12 ms; 1e15 ms (31 700 years) leaves room for any clock
// while keeping omega * (t - t0) far from overflow.
constexpr double kMaxAbsTimeMs = 1e15;

std::vector<TimedImage> ReadTimestamps(const fs::path& path) {
  std::vector<Entry> entries = ReadNameValueFile(path, "capture time in ms");
  for (const Entry& entry : entries) {
    if (!(std::abs(entry.value) <= kMaxAbsTimeMs)) {
      ThrowInputError("{}: line {}: time {} of '{}' is beyond +-1e15 ms; give capture times in milliseconds",
                      path.string(), entry.line, entry.value, entry.file_name);
    }
  }
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.value < b.value; });
  for (std::size_t i = 1; i < entries.size(); ++i) {
    if (entries[i].value == entries[i - 1].value) {
      const Entry& first = entries[i - 1].line < entries[i].line ? entries[i - 1] : entries[i];
      const Entry& second = entries[i - 1].line < entries[i].line ? entries[i] : entries[i - 1];
      ThrowInputError("{}: line {}: time {} ms of '{}' equals that of '{}' on line {}; two views "
                      "cannot have the same capture time, fix the times",
                      path.string(), second.line, second.value, second.file_name, first.file_name, first.line);
    }
  }
  std::vector<TimedImage> images;
  images.reserve(entries.size());
  for (Entry& entry : entries) images.push_back({std::move(entry.file_name), entry.value});
  return images;
}

void WriteTimestamps(const fs::path& path, const std::vector<TimedImage>& images) {
  const std::string source = path.string();
  std::unordered_map<std::string, std::size_t> seen;
  std::string text = "# <file name> <capture time in ms>\n";
  for (std::size_t i = 0; i < images.size(); ++i) {
    const TimedImage& image = images[i];
    if (image.file_name.empty() || image.file_name.find_first_of(" \t\r\n#") != std::string::npos) {
      ThrowInputError("{}: file name '{}' is empty or contains whitespace or '#', which "
                      "timestamps.txt cannot hold; rename the image",
                      source, image.file_name);
    }
    if (!std::isfinite(image.time_ms)) {
      ThrowInputError("{}: time of '{}' is not finite; give a capture time in ms", source, image.file_name);
    }
    if (!seen.emplace(image.file_name, i).second) {
      ThrowInputError("{}: '{}' is listed twice; keep one entry per image", source, image.file_name);
    }
    // Integral times (the usual case) print as plain integers; others use the shortest
    // text that reads back exactly.
    if (image.time_ms == std::floor(image.time_ms) && std::abs(image.time_ms) < 9.0e15) {
      text += fmt::format("{} {}\n", image.file_name, static_cast<long long>(image.time_ms));
    } else {
      text += fmt::format("{} {}\n", image.file_name, image.time_ms);
    }
  }
  WriteBytesAtomically(path, text);
}

std::vector<ImageAngle> ReadAnglesFile(const fs::path& path) {
  std::vector<Entry> entries = ReadNameValueFile(path, "angle in degrees");
  std::vector<ImageAngle> angles;
  angles.reserve(entries.size());
  for (Entry& entry : entries) angles.push_back({std::move(entry.file_name), entry.value});
  return angles;
}

std::vector<ViewPose> ViewsFromTimestamps(const std::vector<TimedImage>& images, double angular_speed_deg_per_s) {
  if (images.empty()) ThrowInputError("timestamps: no images; list one line per image");
  if (!std::isfinite(angular_speed_deg_per_s) || angular_speed_deg_per_s == 0) {
    ThrowInputError("angular_speed_deg_per_s = {}: must be a non-zero number, or every view "
                    "would have the same angle; fix it in rig.yml",
                    angular_speed_deg_per_s);
  }
  std::vector<TimedImage> sorted = images;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const TimedImage& a, const TimedImage& b) { return a.time_ms < b.time_ms; });
  const double first = sorted.front().time_ms;
  std::vector<ViewPose> views;
  views.reserve(sorted.size());
  for (const TimedImage& image : sorted) {
    const double theta = TurnAngleDeg(angular_speed_deg_per_s, image.time_ms, first);
    // Finite times and speed can still overflow (times near 1e308 ms), and a NaN angle
    // would silently poison every pose.
    if (!std::isfinite(theta)) {
      ThrowInputError("timestamps: '{}' at {} ms is {} ms after the first view, which at {} deg/s is not a "
                      "finite turn angle; give capture times in ms",
                      image.file_name, image.time_ms, image.time_ms - first, angular_speed_deg_per_s);
    }
    views.push_back({image.file_name, theta, image.time_ms});
  }
  return views;
}

std::vector<ViewPose> ViewsFromAngles(const std::vector<ImageAngle>& angles) {
  if (angles.empty()) ThrowInputError("`angles_file`: no images; list one line per image");
  std::vector<ViewPose> views;
  views.reserve(angles.size());
  for (const ImageAngle& angle : angles) {
    views.push_back({angle.file_name, angle.theta_deg, std::numeric_limits<double>::quiet_NaN()});
  }
  std::stable_sort(views.begin(), views.end(),
                   [](const ViewPose& a, const ViewPose& b) { return a.theta_deg < b.theta_deg; });
  return views;
}

std::vector<ViewPose> ViewsEvenly(std::vector<std::string> file_names, int n) {
  std::sort(file_names.begin(), file_names.end());
  file_names.erase(std::unique(file_names.begin(), file_names.end()), file_names.end());
  if (n <= 0) {
    ThrowInputError("`views_evenly` {}: give the number of images, {} in this folder", n, file_names.size());
  }
  if (static_cast<std::size_t>(n) != file_names.size()) {
    ThrowInputError("`views_evenly` {}: the folder holds {} images; pass `views_evenly` {} or {} images", n,
                    file_names.size(), file_names.size(),
                    static_cast<std::size_t>(n) > file_names.size() ? "add the missing" : "remove the extra");
  }
  std::vector<ViewPose> views;
  views.reserve(file_names.size());
  for (int i = 0; i < n; ++i) {
    views.push_back({std::move(file_names[i]), 360.0 * i / n, std::numeric_limits<double>::quiet_NaN()});
  }
  return views;
}

}  // namespace panicle3d
