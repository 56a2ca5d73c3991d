#include "panicle3d/core/exif.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>

#include <exiv2/exiv2.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/options.h"

namespace panicle3d {
namespace fs = std::filesystem;
namespace {

// Views closer in time than this need sub-second times: at the paper's 2 deg/s a whole
// second is two degrees of turn.
constexpr double kSubsecondNeededBelowMs = 10000;

void QuietExiv2() {
  static std::once_flag once;
  std::call_once(once, [] { Exiv2::LogMsg::setLevel(Exiv2::LogMsg::mute); });
}

// A tag's text or libexiv2's message as one short line: either may hold anything.
std::string Printable(const std::string& text) {
  std::string line;
  for (const char c : text.substr(0, 60)) line += (c >= 0x20 && c < 0x7F) ? c : '?';
  return text.size() > 60 ? line + "..." : line;
}

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's days_from_civil).
long DaysFromCivil(long y, long m, long d) {
  y -= m <= 2;
  const long era = (y >= 0 ? y : y - 399) / 400;
  const long yoe = y - era * 400;
  const long doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const long doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

std::string Value(const Exiv2::ExifData& exif, const char* key) {
  try {
    const auto it = exif.findKey(Exiv2::ExifKey(key));
    return it == exif.end() ? std::string() : it->toString();
  } catch (const Exiv2::AnyError&) {
    return {};  // a key this libexiv2 does not know is as good as absent
  }
}

// "YYYY:MM:DD HH:MM:SS" as ms since the epoch; false when malformed.
bool ParseDateTime(const std::string& text, double* ms) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, s = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%4d:%2d:%2d %2d:%2d:%2d%c", &y, &mo, &d, &h, &mi, &s, &tail) != 6) return false;
  if (mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || s > 60 || y < 1900) return false;
  *ms = (double(DaysFromCivil(y, mo, d)) * 86400.0 + h * 3600.0 + mi * 60.0 + s) * 1000.0;
  return true;
}

// "+HH:MM" / "-HH:MM" in ms; 0 when empty or malformed.
double OffsetMs(const std::string& text) {
  int h = 0, m = 0;
  char sign = 0;
  if (std::sscanf(text.c_str(), "%c%2d:%2d", &sign, &h, &m) != 3 || (sign != '+' && sign != '-')) return 0;
  return (sign == '-' ? -1.0 : 1.0) * (h * 3600.0 + m * 60.0) * 1000.0;
}

// "123" -> 123 ms, "5" -> 500 ms, "0456" -> 45.6 ms; false unless all digits.
bool SubsecondMs(const std::string& text, double* ms) {
  std::string digits = text;
  while (!digits.empty() && digits.back() == ' ') digits.pop_back();
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) return false;
  *ms = std::stod("0." + digits) * 1000.0;
  return true;
}

}  // namespace

ExifCaptureTime ReadExifCaptureTime(const fs::path& image) {
  QuietExiv2();
  Exiv2::ExifData exif;
  try {
    Exiv2::Image::AutoPtr file = Exiv2::ImageFactory::open(image.string());
    file->readMetadata();
    exif = file->exifData();
  } catch (const Exiv2::AnyError& e) {
    ThrowInputError("{}: cannot read its EXIF ({}); give a timestamps file with `timestamps` instead of exif",
                    image.string(), Printable(e.what()));
  }
  const std::string date = Value(exif, "Exif.Photo.DateTimeOriginal");
  ExifCaptureTime time;
  if (!ParseDateTime(date, &time.time_ms)) {
    ThrowInputError("{}: no EXIF DateTimeOriginal{}; set the camera to record it, or give a timestamps file "
                    "with `timestamps` (docs/formats.md#timestamps-file)",
                    image.string(), date.empty() ? "" : " (it reads '" + Printable(date) + "')");
  }
  double subsecond = 0;
  time.has_subseconds = SubsecondMs(Value(exif, "Exif.Photo.SubSecTimeOriginal"), &subsecond);
  time.time_ms += subsecond - OffsetMs(Value(exif, "Exif.Photo.OffsetTimeOriginal"));
  return time;
}

std::vector<TimedImage> ReadExifTimestamps(const std::vector<fs::path>& images) {
  std::vector<TimedImage> times;
  std::vector<ExifCaptureTime> read;
  for (const fs::path& image : images) {
    read.push_back(ReadExifCaptureTime(image));
    times.push_back({image.filename().string(), read.back().time_ms});
  }
  std::vector<double> sorted;
  for (const TimedImage& t : times) sorted.push_back(t.time_ms);
  std::sort(sorted.begin(), sorted.end());
  bool close = false;
  for (std::size_t i = 1; i < sorted.size(); ++i) close = close || sorted[i] - sorted[i - 1] < kSubsecondNeededBelowMs;
  for (std::size_t i = 0; close && i < images.size(); ++i) {
    if (!read[i].has_subseconds) {
      ThrowInputError("{}: its EXIF has no SubSecTimeOriginal, and views under 10 s apart need capture times finer "
                      "than a second; give a timestamps file with `timestamps` (docs/formats.md#timestamps-file)",
                      images[i].string());
    }
  }
  return times;
}

void ExifTimestampsOptions::Declare(OptionSet& set) {
  set.Path("images", &images_dir, PathRole::kInputFolder, "folder of views whose EXIF holds their capture times");
  set.Path("out", &out_path, PathRole::kOutput, "timestamps file to write, e.g. timestamps.txt").NoEffectOnOutput();
}

void ExifTimestampsOptions::Check() const {
  if (images_dir.empty()) ThrowOptionError("images", "give the folder of views");
  if (out_path.empty()) ThrowOptionError("out", "give the timestamps file to write, e.g. timestamps.txt");
}

std::vector<TimedImage> WriteExifTimestamps(const ExifTimestampsOptions& options) {
  options.Check();
  const std::vector<fs::path> images = ListImages(options.images_dir);
  const std::vector<TimedImage> times = ReadExifTimestamps(images);
  WriteTimestamps(options.out_path, times);
  return times;
}

std::vector<unsigned char> WithExifCaptureTime(const std::vector<unsigned char>& bytes, double time_ms) {
  QuietExiv2();
  const long long ms = std::llround(time_ms);
  const long seconds = long(ms >= 0 ? ms / 1000 : (ms - 999) / 1000);
  const long days = seconds >= 0 ? seconds / 86400 : (seconds - 86399) / 86400;
  const long in_day = seconds - days * 86400;
  // civil_from_days (H. Hinnant), the inverse of DaysFromCivil.
  const long z = days + 719468, era = (z >= 0 ? z : z - 146096) / 146097, doe = z - era * 146097;
  const long yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365, doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const long mp = (5 * doy + 2) / 153, d = doy - (153 * mp + 2) / 5 + 1, m = mp + (mp < 10 ? 3 : -9);
  const long y = yoe + era * 400 + (m <= 2);
  char date[64], subsecond[16];
  std::snprintf(date, sizeof date, "%04ld:%02ld:%02ld %02ld:%02ld:%02ld", y, m, d, in_day / 3600, in_day / 60 % 60,
                in_day % 60);
  std::snprintf(subsecond, sizeof subsecond, "%03d", int(ms - (long long)seconds * 1000));
  try {
    Exiv2::Image::AutoPtr image = Exiv2::ImageFactory::open(bytes.data(), long(bytes.size()));
    image->readMetadata();
    Exiv2::ExifData& exif = image->exifData();
    exif["Exif.Photo.DateTimeOriginal"] = std::string(date);
    exif["Exif.Photo.SubSecTimeOriginal"] = std::string(subsecond);
    image->writeMetadata();
    Exiv2::BasicIo& io = image->io();
    io.open();
    const Exiv2::DataBuf written = io.read(long(io.size()));
    io.close();
    return std::vector<unsigned char>(written.pData_, written.pData_ + written.size_);
  } catch (const Exiv2::AnyError& e) {
    ThrowInternalError("cannot write the EXIF capture time ({})", e.what());
  }
}

}  // namespace panicle3d
