#include "panicle3d/core/image_io.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;

class CoreImageIoTest : public testing::ScratchTest {
 protected:
  // Smooth gradient: compresses well and survives JPEG with small errors.
  static cv::Mat Gradient(int width, int height) {
    cv::Mat image(height, width, CV_8UC3);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        image.at<cv::Vec3b>(y, x) =
            cv::Vec3b(static_cast<uchar>(x * 255 / width), static_cast<uchar>(y * 255 / height), 128);
      }
    }
    return image;
  }

  static void ExpectInputError(const std::function<void()>& call, const std::string& file, const std::string& needle) {
    try {
      call();
      ADD_FAILURE() << "expected InputError containing '" << needle << "'";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(file), std::string::npos) << message;
      EXPECT_NE(message.find(needle), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
};

TEST_F(CoreImageIoTest, JpegReducedDecodeSizes) {
  const fs::path path = dir_ / "view.jpg";
  const cv::Mat image = Gradient(600, 400);
  WriteImage(path, image);
  const cv::Mat full = ReadImage(path);
  ASSERT_EQ(full.type(), CV_8UC3);
  EXPECT_EQ(full.size(), cv::Size(600, 400));
  EXPECT_LT(cv::norm(full, image, cv::NORM_INF), 12.0);
  EXPECT_EQ(ReadImage(path, 2).size(), cv::Size(300, 200));
  EXPECT_EQ(ReadImage(path, 4).size(), cv::Size(150, 100));
  EXPECT_EQ(ReadImage(path, 8).size(), cv::Size(75, 50));
  const cv::Mat half = ReadImage(path, 2);
  EXPECT_EQ(half.type(), CV_8UC3);
  // Pixel (100, 50) of the half-size image covers full-size pixels (200..201, 100..101).
  const cv::Vec3b centre = half.at<cv::Vec3b>(50, 100);
  EXPECT_NEAR(centre[0], 200 * 255 / 600, 6);
  EXPECT_NEAR(centre[1], 100 * 255 / 400, 6);
}

TEST_F(CoreImageIoTest, JpegReducedSizeRoundsUpLikeLibjpeg) {
  const fs::path path = dir_ / "odd.jpeg";
  WriteImage(path, Gradient(601, 399));
  EXPECT_EQ(ReadImage(path, 2).size(), cv::Size(301, 200));
  EXPECT_EQ(ReadImage(path, 8).size(), cv::Size(76, 50));
}

TEST_F(CoreImageIoTest, PngIsLosslessAndReducedWithAreaAveraging) {
  const fs::path path = dir_ / "view.png";
  cv::Mat image(4, 6, CV_8UC3, cv::Scalar(0, 0, 0));
  image(cv::Rect(0, 0, 2, 2)).setTo(cv::Scalar(100, 200, 40));
  image.at<cv::Vec3b>(0, 2) = cv::Vec3b(40, 80, 120);  // block (2..3, 0..1) averages to a quarter
  WriteImage(path, image);
  const cv::Mat full = ReadImage(path);
  EXPECT_EQ(cv::norm(full, image, cv::NORM_INF), 0.0);
  const cv::Mat half = ReadImage(path, 2);
  ASSERT_EQ(half.size(), cv::Size(3, 2));
  EXPECT_EQ(half.at<cv::Vec3b>(0, 0), cv::Vec3b(100, 200, 40));
  EXPECT_EQ(half.at<cv::Vec3b>(0, 1), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(half.at<cv::Vec3b>(1, 2), cv::Vec3b(0, 0, 0));
}

TEST_F(CoreImageIoTest, GreyTiffIsReturnedAsBgr) {
  const fs::path path = dir_ / "grey.TIF";
  cv::Mat grey(10, 20, CV_8UC1, cv::Scalar(77));
  WriteImage(path, grey);
  const cv::Mat back = ReadImage(path, 4);
  ASSERT_EQ(back.type(), CV_8UC3);
  EXPECT_EQ(back.size(), cv::Size(5, 3));
  EXPECT_EQ(back.at<cv::Vec3b>(2, 4), cv::Vec3b(77, 77, 77));
}

TEST_F(CoreImageIoTest, BadReductionIsInputError) {
  const fs::path path = dir_ / "view.png";
  WriteImage(path, Gradient(8, 8));
  ExpectInputError([&] { ReadImage(path, 3); }, "view.png", "reduction 3");
}

TEST_F(CoreImageIoTest, MissingImageIsInputError) {
  ExpectInputError([&] { ReadImage(dir_ / "absent.jpg"); }, "absent.jpg", "not found");
}

TEST_F(CoreImageIoTest, CorruptImageIsInputError) {
  const fs::path path = dir_ / "noise.jpg";
  std::mt19937 random(7);
  std::string bytes(5000, '\0');
  for (char& c : bytes) c = static_cast<char>(random());
  bytes[0] = 'N';  // not accidentally a JPEG/PNG signature
  std::ofstream(path, std::ios::binary) << bytes;
  ExpectInputError([&] { ReadImage(path); }, "noise.jpg", "cannot decode");
  ExpectInputError([&] { ReadImage(path); }, "noise.jpg", "re-export or remove it");
  std::ofstream(dir_ / "empty.png", std::ios::binary).flush();
  ExpectInputError([&] { ReadImage(dir_ / "empty.png"); }, "empty.png", "cannot decode");
}

TEST_F(CoreImageIoTest, TruncatedJpegIsInputError) {
  std::vector<unsigned char> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", Gradient(200, 200), jpeg));
  const fs::path path = dir_ / "cut.jpg";
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size() / 2));
  ExpectInputError([&] { ReadImage(path); }, "cut.jpg", "truncated");
}

// The JPEG decoder sees what OpenCV's would have returned, pixel for pixel, at every
// reduction and for greyscale files: only its handling of libjpeg's warnings differs.
TEST_F(CoreImageIoTest, JpegDecodeEqualsOpenCvsAtEveryReduction) {
  cv::Mat image(399, 601, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::GaussianBlur(image, image, cv::Size(5, 5), 1.5);
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  for (const auto& [name, pixels] : {std::pair<const char*, cv::Mat>{"colour.jpg", image}, {"grey.jpg", grey}}) {
    std::vector<unsigned char> bytes;
    ASSERT_TRUE(cv::imencode(".jpg", pixels, bytes, {cv::IMWRITE_JPEG_QUALITY, 90}));
    std::ofstream(dir_ / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    const std::pair<int, int> flags[] = {{1, cv::IMREAD_COLOR},
                                         {2, cv::IMREAD_REDUCED_COLOR_2},
                                         {4, cv::IMREAD_REDUCED_COLOR_4},
                                         {8, cv::IMREAD_REDUCED_COLOR_8}};
    for (const auto& [reduction, flag] : flags) {
      const cv::Mat expected = cv::imdecode(bytes, flag | cv::IMREAD_IGNORE_ORIENTATION);
      const cv::Mat decoded = ReadImage(dir_ / name, reduction);
      ASSERT_EQ(decoded.size(), expected.size()) << name << " 1/" << reduction;
      ASSERT_EQ(decoded.type(), CV_8UC3);
      EXPECT_EQ(cv::norm(decoded, expected, cv::NORM_INF), 0.0) << name << " 1/" << reduction;
    }
  }
}

// 200 bytes of the entropy-coded data overwritten: the file still decodes (as garbage),
// so only libjpeg's warning tells. Refused by default; accepted, as decoded, and noted once
// when the caller passes a log.
TEST_F(CoreImageIoTest, CorruptJpegDataIsRefusedUnlessAccepted) {
  const fs::path path = dir_ / "damaged.jpg";
  cv::Mat noise(480, 640, CV_8UC3);
  cv::randu(noise, cv::Scalar::all(0), cv::Scalar::all(256));
  WriteImage(path, noise);  // plenty of entropy-coded data to damage
  testing::DamageJpeg(path);
  const std::string damaged = testing::Slurp(path);
  ASSERT_FALSE(cv::imdecode(std::vector<unsigned char>(damaged.begin(), damaged.end()), cv::IMREAD_COLOR).empty())
      << "OpenCV would have used it";
  ExpectInputError([&] { ReadImage(path); }, "damaged.jpg", "corrupt or truncated JPEG data");
  ExpectInputError([&] { ReadImage(path, 4); }, "damaged.jpg", "`allow_corrupt_images`");
  CorruptImageLog log;
  EXPECT_EQ(ReadImage(path, 1, &log).size(), cv::Size(640, 480));
  EXPECT_EQ(ReadImage(path, 2, &log).size(), cv::Size(320, 240));
  ASSERT_EQ(log.Lines().size(), 1u);
  EXPECT_NE(log.Lines().front().find("damaged.jpg"), std::string::npos);
  // An intact file leaves the log alone.
  WriteImage(dir_ / "intact.jpg", Gradient(64, 48));
  CorruptImageLog quiet;
  ReadImage(dir_ / "intact.jpg", 1, &quiet);
  EXPECT_TRUE(quiet.Lines().empty());
}

// PNGs decoded by libpng itself give OpenCV's pixels for every sample layout, and a
// damaged one is a one-line error, with nothing printed by libpng.
TEST_F(CoreImageIoTest, PngDecodeEqualsOpenCvsAndADamagedOneIsOneLine) {
  cv::Mat bgr(37, 53, CV_8UC3);
  cv::randu(bgr, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::Mat bgra, grey, deep, deep_grey;
  cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  bgr.convertTo(deep, CV_16UC3, 257.0, 3);
  grey.convertTo(deep_grey, CV_16UC1, 251.0);
  for (const auto& [name, pixels] : std::vector<std::pair<std::string, cv::Mat>>{
           {"bgr", bgr}, {"bgra", bgra}, {"grey", grey}, {"deep", deep}, {"deep_grey", deep_grey}}) {
    std::vector<unsigned char> bytes;
    ASSERT_TRUE(cv::imencode(".png", pixels, bytes));
    const fs::path path = dir_ / (name + ".png");
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    const cv::Mat expected = cv::imdecode(bytes, cv::IMREAD_COLOR);
    EXPECT_EQ(cv::norm(ReadImage(path), expected, cv::NORM_INF), 0.0) << name;
  }
  cv::Mat mask = cv::Mat::zeros(37, 53, CV_8UC1);
  mask(cv::Rect(5, 7, 20, 11)).setTo(255);
  std::vector<unsigned char> bilevel;
  ASSERT_TRUE(cv::imencode(".png", mask, bilevel, {cv::IMWRITE_PNG_BILEVEL, 1}));
  std::ofstream(dir_ / "bilevel.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(bilevel.data()), std::streamsize(bilevel.size()));
  EXPECT_EQ(cv::countNonZero(ReadMask(dir_ / "bilevel.png") != mask), 0) << "a 1-bit mask reads as 0/255";
  ExpectInputError([&] { ReadMask(dir_ / "deep_grey.png"); }, "deep_grey.png", "not 8-bit");
  ExpectInputError([&] { ReadMask(dir_ / "bgr.png"); }, "bgr.png", "3 channels");

  for (const char* name : {"bgr", "grey"}) {
    std::string png = testing::Slurp(dir_ / (std::string(name) + ".png"));
    png[png.find("IDAT") + 12] ^= 0x5A;  // image data changed: its CRC no longer matches
    std::ofstream(dir_ / (std::string("damaged_") + name + ".png"), std::ios::binary) << png;
  }
  ::testing::internal::CaptureStderr();
  ExpectInputError([&] { ReadImage(dir_ / "damaged_bgr.png"); }, "damaged_bgr.png", "corrupt PNG");
  ExpectInputError([&] { ReadMask(dir_ / "damaged_grey.png"); }, "damaged_grey.png", "corrupt PNG");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "") << "libpng printed its own message";
}

TEST_F(CoreImageIoTest, MaskRoundTripIs0And255) {
  cv::Mat mask(40, 60, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(10, 5, 20, 15)).setTo(1);  // any non-zero is written as foreground
  mask(cv::Rect(40, 20, 5, 5)).setTo(200);
  const fs::path path = dir_ / "view.png";
  WriteMask(path, mask);
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_8UC1);
  EXPECT_EQ(raw.at<uchar>(5, 10), 255);
  EXPECT_EQ(raw.at<uchar>(22, 42), 255);
  EXPECT_EQ(raw.at<uchar>(0, 0), 0);
  const cv::Mat back = ReadMask(path, cv::Size(60, 40));
  ASSERT_EQ(back.type(), CV_8UC1);
  cv::Mat expected;
  cv::compare(mask, 0, expected, cv::CMP_NE);
  EXPECT_EQ(cv::countNonZero(back != expected), 0);
  EXPECT_EQ(cv::countNonZero(back), 20 * 15 + 5 * 5);
  EXPECT_EQ(fs::directory_iterator(dir_)->path().filename(), "view.png");  // no temp file left
}

TEST_F(CoreImageIoTest, MaskWithValueOneIsAccepted) {
  cv::Mat mask(8, 8, CV_8UC1, cv::Scalar(0));
  mask.at<uchar>(3, 4) = 1;
  mask.at<uchar>(7, 7) = 255;
  const fs::path path = dir_ / "ones.png";
  ASSERT_TRUE(cv::imwrite(path.string(), mask));
  const cv::Mat back = ReadMask(path);
  EXPECT_EQ(back.at<uchar>(3, 4), 255);
  EXPECT_EQ(back.at<uchar>(7, 7), 255);
  EXPECT_EQ(cv::countNonZero(back), 2);
}

TEST_F(CoreImageIoTest, MaskWithOtherValueIsRejected) {
  cv::Mat mask(8, 8, CV_8UC1, cv::Scalar(0));
  mask.at<uchar>(2, 5) = 7;
  const fs::path path = dir_ / "seven.png";
  ASSERT_TRUE(cv::imwrite(path.string(), mask));
  ExpectInputError([&] { ReadMask(path); }, "seven.png", "value 7 at pixel (5, 2)");
}

TEST_F(CoreImageIoTest, MaskWithWrongSizeNamesBothSizes) {
  const fs::path path = dir_ / "small.png";
  WriteMask(path, cv::Mat(400, 600, CV_8UC1, cv::Scalar(255)));
  ExpectInputError([&] { ReadMask(path, cv::Size(640, 480)); }, "small.png", "mask is 600x400 but 640x480 is expected");
}

TEST_F(CoreImageIoTest, MultiChannelOr16BitMaskIsRejected) {
  const fs::path colour = dir_ / "colour.png";
  ASSERT_TRUE(cv::imwrite(colour.string(), cv::Mat(4, 4, CV_8UC3, cv::Scalar(255, 255, 255))));
  ExpectInputError([&] { ReadMask(colour); }, "colour.png", "3 channels");
  const fs::path deep = dir_ / "deep.png";
  ASSERT_TRUE(cv::imwrite(deep.string(), cv::Mat(4, 4, CV_16UC1, cv::Scalar(255))));
  ExpectInputError([&] { ReadMask(deep); }, "deep.png", "not 8-bit");
  ExpectInputError([&] { ReadMask(dir_ / "absent.png"); }, "absent.png", "not found");
}

TEST_F(CoreImageIoTest, WriteMaskRejectsBadInput) {
  ExpectInputError([&] { WriteMask(dir_ / "m.png", cv::Mat(4, 4, CV_8UC3, cv::Scalar(0))); }, "m.png",
                   "8-bit single-channel");
  ExpectInputError([&] { WriteMask(dir_ / "m.png", cv::Mat()); }, "m.png", "8-bit single-channel");
  ExpectInputError([&] { WriteMask(dir_ / "m.jpg", cv::Mat(4, 4, CV_8UC1, cv::Scalar(0))); }, "m.jpg", ".png");
  EXPECT_TRUE(fs::is_empty(dir_));
}

TEST_F(CoreImageIoTest, WriteImageRejectsUnknownExtensionAndBadType) {
  ExpectInputError([&] { WriteImage(dir_ / "a.bmp", Gradient(4, 4)); }, "a.bmp", "extension");
  ExpectInputError([&] { WriteImage(dir_ / "a.png", cv::Mat(4, 4, CV_32FC3)); }, "a.png", "8-bit");
  ExpectInputError([&] { WriteImage(dir_ / "a.jpg", Gradient(4, 4), 0); }, "a.jpg", "quality");
  EXPECT_TRUE(fs::is_empty(dir_));
}

TEST_F(CoreImageIoTest, ListImagesFiltersCaseInsensitivelyAndSortsByName) {
  for (const char* name :
       {"b.JPG", "a.png", "c.TiFf", "d.jpeg", "e.tif", "notes.txt", ".hidden.jpg", "f.bmp", "noext"}) {
    std::ofstream(dir_ / name) << "x";
  }
  fs::create_directories(dir_ / "sub.jpg");  // a folder, not an image
  const auto images = ListImages(dir_);
  std::vector<std::string> names;
  for (const auto& path : images) {
    EXPECT_EQ(path.parent_path(), dir_);
    names.push_back(path.filename().string());
  }
  EXPECT_EQ(names, (std::vector<std::string>{"a.png", "b.JPG", "c.TiFf", "d.jpeg", "e.tif"}));
}

TEST_F(CoreImageIoTest, ListImagesRejectsMissingOrEmptyFolder) {
  ExpectInputError([&] { ListImages(dir_ / "absent"); }, "absent", "not found");
  std::ofstream(dir_ / "readme.txt") << "x";
  ExpectInputError([&] { ListImages(dir_); }, dir_.filename().string(), "holds no image");
  ExpectInputError([&] { ListImages(dir_ / "readme.txt"); }, "readme.txt", "not a folder");
}

}  // namespace
}  // namespace panicle3d
