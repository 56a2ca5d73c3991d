#pragma once
// Capture times in the photos' own EXIF (libexiv2): DateTimeOriginal with
// SubSecTimeOriginal and, where the camera writes it, OffsetTimeOriginal. What
// `--timestamps exif` and `panicle3d timestamps` read, and what the simulator writes into
// its JPEGs, so that the path is tested end to end.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "panicle3d/core/timestamps.h"

namespace panicle3d {

// The value that makes a `timestamps` option read the views' EXIF instead of a file.
inline constexpr const char* kExifTimestamps = "exif";
inline bool IsExifTimestamps(const std::filesystem::path& timestamps) { return timestamps == kExifTimestamps; }

struct ExifCaptureTime {
  double time_ms = 0;           // since 1970-01-01 00:00 UTC (local time when the offset is absent)
  bool has_subseconds = false;  // SubSecTimeOriginal was present
};

// Throws InputError naming the file when it has no readable EXIF DateTimeOriginal.
ExifCaptureTime ReadExifCaptureTime(const std::filesystem::path& image);

// The capture time of every image (ListImages order). Throws InputError naming the file
// when one has no DateTimeOriginal, or when views lie under 10 s apart and one has no
// SubSecTimeOriginal (whole seconds would misplace their turn angles by degrees).
std::vector<TimedImage> ReadExifTimestamps(const std::vector<std::filesystem::path>& images);

class OptionSet;

// `panicle3d timestamps`: a timestamps file from the EXIF of a folder of views.
struct ExifTimestampsOptions {
  std::filesystem::path images_dir;  // the views (required)
  std::filesystem::path out_path;    // the timestamps file to write (required)

  void Declare(OptionSet& set);
  void Check() const;
};

// Writes out_path (docs/formats.md#timestamps-file, ms since 1970-01-01) atomically and
// returns its lines; throws InputError as ReadExifTimestamps does, writing nothing.
std::vector<TimedImage> WriteExifTimestamps(const ExifTimestampsOptions& options);

// `bytes` (a JPEG) with DateTimeOriginal and SubSecTimeOriginal (milliseconds, three
// digits) set to `time_ms` (rounded to the millisecond) since 1970-01-01 00:00, without an
// offset, as a camera set to UTC writes them.
std::vector<unsigned char> WithExifCaptureTime(const std::vector<unsigned char>& bytes, double time_ms);

}  // namespace panicle3d
