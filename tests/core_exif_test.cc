// EXIF capture times: what the simulator writes reads back to the millisecond, and a view
// without the tags, or without sub-seconds where views are seconds apart, is refused.
#include "panicle3d/core/exif.h"

#include <fstream>

#include <gtest/gtest.h>
#include <exiv2/exiv2.hpp>
#include <opencv2/imgcodecs.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;

constexpr double kDay = 1780272000000.0;  // 2026-06-01 00:00 UTC

void WriteBytes(const fs::path& path, const std::vector<unsigned char>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

std::vector<unsigned char> PlainJpeg() {
  cv::Mat image(48, 64, CV_8UC3, cv::Scalar(20, 140, 90));
  std::vector<unsigned char> bytes;
  EXPECT_TRUE(cv::imencode(".jpg", image, bytes));
  return bytes;
}

void ExpectInputErrorNaming(const std::function<void()>& call, const std::string& file, const std::string& needle) {
  try {
    call();
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(CoreExif, CaptureTimesRoundTripToTheMillisecondAndLeaveThePixelsAlone) {
  testing::ScratchDir dir;
  const std::vector<unsigned char> plain = PlainJpeg();
  for (const double ms : {kDay + 36000000.0, kDay + 36002013.0, kDay + 86399999.0, 0.0, 951782400123.0}) {
    WriteBytes(dir / "view.jpg", WithExifCaptureTime(plain, ms));
    const ExifCaptureTime time = ReadExifCaptureTime(dir / "view.jpg");
    EXPECT_EQ(time.time_ms, ms);
    EXPECT_TRUE(time.has_subseconds);
    EXPECT_EQ(cv::norm(ReadImage(dir / "view.jpg"), cv::imdecode(plain, cv::IMREAD_COLOR), cv::NORM_INF), 0.0);
  }
}

// A camera that writes an offset: local 12:00:00.5 at +02:00 is 10:00:00.5 UTC.
TEST(CoreExif, TheOffsetTagGivesUtc) {
  testing::ScratchDir dir;
  const std::vector<unsigned char> plain = PlainJpeg();
  Exiv2::Image::AutoPtr image = Exiv2::ImageFactory::open(plain.data(), long(plain.size()));
  image->readMetadata();
  image->exifData()["Exif.Photo.DateTimeOriginal"] = std::string("2026:06:01 12:00:00");
  image->exifData()["Exif.Photo.SubSecTimeOriginal"] = std::string("5");
  image->exifData()["Exif.Photo.OffsetTimeOriginal"] = std::string("+02:00");
  image->writeMetadata();
  image->io().open();
  const Exiv2::DataBuf bytes = image->io().read(long(image->io().size()));
  WriteBytes(dir / "offset.jpg", std::vector<unsigned char>(bytes.pData_, bytes.pData_ + bytes.size_));
  EXPECT_EQ(ReadExifCaptureTime(dir / "offset.jpg").time_ms, kDay + 36000500.0);
}

TEST(CoreExif, MissingTagsAreInputErrorsNamingTheFile) {
  testing::ScratchDir dir;
  WriteBytes(dir / "bare.jpg", PlainJpeg());
  ExpectInputErrorNaming([&] { ReadExifCaptureTime(dir / "bare.jpg"); }, "bare.jpg", "no EXIF DateTimeOriginal");

  // Whole seconds only: fine for views a minute apart, refused for views 2 s apart.
  const std::vector<unsigned char> plain = PlainJpeg();
  auto whole_seconds = [&](const fs::path& path, const char* when) {
    Exiv2::Image::AutoPtr image = Exiv2::ImageFactory::open(plain.data(), long(plain.size()));
    image->readMetadata();
    image->exifData()["Exif.Photo.DateTimeOriginal"] = std::string(when);
    image->writeMetadata();
    image->io().open();
    const Exiv2::DataBuf bytes = image->io().read(long(image->io().size()));
    WriteBytes(path, std::vector<unsigned char>(bytes.pData_, bytes.pData_ + bytes.size_));
  };
  whole_seconds(dir / "a.jpg", "2026:06:01 10:00:00");
  whole_seconds(dir / "b.jpg", "2026:06:01 10:01:00");
  const auto slow = ReadExifTimestamps({dir / "a.jpg", dir / "b.jpg"});
  EXPECT_EQ(slow[1].time_ms - slow[0].time_ms, 60000.0);
  whole_seconds(dir / "c.jpg", "2026:06:01 10:00:02");
  ExpectInputErrorNaming([&] { ReadExifTimestamps({dir / "a.jpg", dir / "c.jpg"}); }, "a.jpg", "SubSecTimeOriginal");
}

}  // namespace
}  // namespace panicle3d
