#include "panicle3d/core/timestamps.h"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "panicle3d/core/error.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;

class CoreTimestampsTest : public testing::ScratchTest {
 protected:
  template <typename Read>
  void ExpectError(Read read, const std::string& text, const std::string& needle) {
    const fs::path path = WriteText("timestamps.txt", text);
    try {
      read(path);
      ADD_FAILURE() << "expected InputError containing '" << needle << "' for:\n" << text;
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("timestamps.txt"), std::string::npos) << message;
      EXPECT_NE(message.find(needle), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
  void ExpectTimestampsError(const std::string& text, const std::string& needle) {
    ExpectError([](const fs::path& p) { return ReadTimestamps(p); }, text, needle);
  }
  void ExpectAnglesError(const std::string& text, const std::string& needle) {
    ExpectError([](const fs::path& p) { return ReadAnglesFile(p); }, text, needle);
  }
};

TEST_F(CoreTimestampsTest, ReadsCommentsBlankLinesAnyOrderSortedByTime) {
  const auto images = ReadTimestamps(WriteText("timestamps.txt", "# capture log\n"
                                                                 "\n"
                                                                 "IMG_0003.jpg 4000   # third\n"
                                                                 "  IMG_0001.jpg\t1000.5\r\n"
                                                                 "IMG_0002.jpg 2.5e3\n"
                                                                 "   \n"
                                                                 "IMG_0000.jpg -20\n"));
  ASSERT_EQ(images.size(), 4u);
  EXPECT_EQ(images[0].file_name, "IMG_0000.jpg");
  EXPECT_EQ(images[0].time_ms, -20.0);
  EXPECT_EQ(images[1].file_name, "IMG_0001.jpg");
  EXPECT_EQ(images[1].time_ms, 1000.5);
  EXPECT_EQ(images[2].file_name, "IMG_0002.jpg");
  EXPECT_EQ(images[2].time_ms, 2500.0);
  EXPECT_EQ(images[3].file_name, "IMG_0003.jpg");
  EXPECT_EQ(images[3].time_ms, 4000.0);
}

TEST_F(CoreTimestampsTest, WriteRoundTripsWithIntegerMilliseconds) {
  const std::vector<TimedImage> images = {
      {"b.jpg", 2000}, {"a.jpg", 0}, {"c.jpg", 2000.25}, {"d.jpg", 1.0 / 3.0}, {"e.jpg", 1700000000123.0}};
  const fs::path path = dir_ / "timestamps.txt";
  WriteTimestamps(path, images);
  const std::string text = Slurp(path);
  EXPECT_NE(text.find("\nb.jpg 2000\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\na.jpg 0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nc.jpg 2000.25\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\ne.jpg 1700000000123\n"), std::string::npos) << text;
  const auto back = ReadTimestamps(path);
  ASSERT_EQ(back.size(), 5u);
  const std::vector<std::string> order = {"a.jpg", "d.jpg", "b.jpg", "c.jpg", "e.jpg"};
  const std::vector<double> times = {0, 1.0 / 3.0, 2000, 2000.25, 1700000000123.0};
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].file_name, order[i]);
    EXPECT_EQ(back[i].time_ms, times[i]);  // exact, including 1/3
  }
}

TEST_F(CoreTimestampsTest, WriteRejectsUnreadableEntries) {
  const fs::path path = dir_ / "timestamps.txt";
  EXPECT_THROW(WriteTimestamps(path, {{"my image.jpg", 0}}), InputError);
  EXPECT_THROW(WriteTimestamps(path, {{"a#b.jpg", 0}}), InputError);
  EXPECT_THROW(WriteTimestamps(path, {{"a.jpg", std::nan("")}}), InputError);
  EXPECT_THROW(WriteTimestamps(path, {{"a.jpg", 0}, {"a.jpg", 1}}), InputError);
  EXPECT_FALSE(fs::exists(path));
}

TEST_F(CoreTimestampsTest, MissingFileIsInputError) {
  try {
    ReadTimestamps(dir_ / "timestamps.txt");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("timestamps.txt: file not found"), std::string::npos);
  }
  EXPECT_THROW(ReadAnglesFile(dir_ / "angles.txt"), InputError);
}

TEST_F(CoreTimestampsTest, WrongFieldCountQuotesLineNumber) {
  ExpectTimestampsError("a.jpg 0\n# comment\nb.jpg 1 2\n", "line 3 has 3 fields");
  ExpectTimestampsError("a.jpg 0\nb.jpg\n", "line 2 has 1 fields");
  ExpectTimestampsError("my image.jpg 10\n", "line 1 has 3 fields");
  ExpectAnglesError("a.jpg 0 extra\n", "line 1 has 3 fields");
}

TEST_F(CoreTimestampsTest, NonNumericOrNonFiniteValuesAreRejected) {
  ExpectTimestampsError("a.jpg 0\nb.jpg 12ms\n", "line 2: '12ms' is not a finite number");
  ExpectTimestampsError("a.jpg nan\n", "line 1: 'nan' is not a finite number");
  ExpectTimestampsError("a.jpg inf\n", "line 1: 'inf' is not a finite number");
  ExpectTimestampsError("a.jpg 1e999\n", "line 1: '1e999' is not a finite number");
  ExpectAnglesError("a.jpg ten\n", "line 1: 'ten' is not a finite number");
}

TEST_F(CoreTimestampsTest, DuplicateFileNamesAreRejected) {
  ExpectTimestampsError("a.jpg 0\nb.jpg 1\na.jpg 2\n", "line 3: 'a.jpg' is already listed on line 1");
  ExpectAnglesError("a.jpg 0\na.jpg 10\n", "line 2: 'a.jpg' is already listed on line 1");
}

TEST_F(CoreTimestampsTest, DuplicateTimesAreRejected) {
  ExpectTimestampsError("b.jpg 500\na.jpg 0\nc.jpg 500.0\n",
                        "line 3: time 500 ms of 'c.jpg' equals that of 'b.jpg' on line 1");
}

TEST_F(CoreTimestampsTest, EmptyFileIsRejected) {
  ExpectTimestampsError("", "lists no images");
  ExpectTimestampsError("# only a comment\n\n", "lists no images");
  ExpectAnglesError("\n", "lists no images");
}

TEST_F(CoreTimestampsTest, ReadsAnglesInFileOrder) {
  const auto angles = ReadAnglesFile(WriteText("angles.txt", "b.png 90 # quarter\na.png -45.5\nc.png 90\n"));
  ASSERT_EQ(angles.size(), 3u);
  EXPECT_EQ(angles[0].file_name, "b.png");
  EXPECT_EQ(angles[0].theta_deg, 90.0);
  EXPECT_EQ(angles[1].file_name, "a.png");
  EXPECT_EQ(angles[1].theta_deg, -45.5);
  EXPECT_EQ(angles[2].file_name, "c.png");
}

TEST_F(CoreTimestampsTest, ViewsFromTimestampsUseSignedSpeedFromFirstTime) {
  const std::vector<TimedImage> images = {{"c.jpg", 11000}, {"a.jpg", 1000}, {"b.jpg", 1250}};
  const auto views = ViewsFromTimestamps(images, -2.0);
  ASSERT_EQ(views.size(), 3u);
  EXPECT_EQ(views[0].file_name, "a.jpg");
  EXPECT_DOUBLE_EQ(views[0].theta_deg, 0.0);
  EXPECT_EQ(views[0].time_ms, 1000.0);
  EXPECT_EQ(views[1].file_name, "b.jpg");
  EXPECT_DOUBLE_EQ(views[1].theta_deg, -0.5);
  EXPECT_EQ(views[2].file_name, "c.jpg");
  EXPECT_DOUBLE_EQ(views[2].theta_deg, -20.0);
  EXPECT_EQ(views[2].time_ms, 11000.0);
}

TEST_F(CoreTimestampsTest, ViewsFromTimestampsRejectsZeroSpeedAndNoImages) {
  EXPECT_THROW(ViewsFromTimestamps({{"a.jpg", 0}, {"b.jpg", 1}}, 0.0), InputError);
  EXPECT_THROW(ViewsFromTimestamps({{"a.jpg", 0}}, std::nan("")), InputError);
  EXPECT_THROW(ViewsFromTimestamps({}, 2.0), InputError);
}

// Found by fuzz/fuzz_timestamps (corpus: invalid_angle_overflow.txt): finite times of
// 1e308 ms overflowed omega * (t - t0) to an infinite turn angle.
TEST_F(CoreTimestampsTest, TimesBeyondRangeAreRejected) {
  ExpectTimestampsError("a.jpg 1e308\nb.jpg 5\n", "line 1: time 1e+308 of 'a.jpg' is beyond +-1e15 ms");
  ExpectTimestampsError("a.jpg 0\nb.jpg -2e15\n", "line 2");
  EXPECT_EQ(ReadTimestamps(WriteText("t.txt", "a.jpg 1e15\nb.jpg -1e15\n")).size(), 2u);
  // The angle file has no such limit: any finite angle is a valid turn.
  EXPECT_EQ(ReadAnglesFile(WriteText("a.txt", "a.jpg 1e308\nb.jpg 5\n")).size(), 2u);
}

TEST_F(CoreTimestampsTest, ViewsFromTimestampsRejectsAnOverflowingAngle) {
  try {
    ViewsFromTimestamps({{"a.jpg", -1e15}, {"b.jpg", 1e15}}, 1e300);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'b.jpg' at 1000000000000000 ms is 2000000000000000 ms after the first view"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(CoreTimestampsTest, HugeFileIsRefusedWithoutReadingIt) {
  ExpectTimestampsError("a.jpg 0\n# " + std::string(17 << 20, 'x') + "\n", "far too large");
}

TEST_F(CoreTimestampsTest, ViewsFromAnglesSortedByThetaWithUnknownTime) {
  const auto views = ViewsFromAngles({{"b.png", 90}, {"a.png", -45.5}, {"c.png", 10}});
  ASSERT_EQ(views.size(), 3u);
  EXPECT_EQ(views[0].file_name, "a.png");
  EXPECT_EQ(views[0].theta_deg, -45.5);
  EXPECT_EQ(views[1].file_name, "c.png");
  EXPECT_EQ(views[2].file_name, "b.png");
  EXPECT_EQ(views[2].theta_deg, 90.0);
  for (const auto& view : views) EXPECT_TRUE(std::isnan(view.time_ms));
  EXPECT_THROW(ViewsFromAngles({}), InputError);
}

TEST_F(CoreTimestampsTest, ViewsEvenlySortsByNameAndSpaces360OverN) {
  const auto views = ViewsEvenly({"v03.jpg", "v01.jpg", "v04.jpg", "v02.jpg"}, 4);
  ASSERT_EQ(views.size(), 4u);
  const char* names[] = {"v01.jpg", "v02.jpg", "v03.jpg", "v04.jpg"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(views[i].file_name, names[i]);
    EXPECT_EQ(views[i].theta_deg, 90.0 * i);
    EXPECT_TRUE(std::isnan(views[i].time_ms));
  }
  const auto ninety = ViewsEvenly(std::vector<std::string>(1, "x"), 1);
  EXPECT_EQ(ninety[0].theta_deg, 0.0);
}

TEST_F(CoreTimestampsTest, ViewsEvenlyCountMustMatch) {
  try {
    ViewsEvenly({"a.jpg", "b.jpg", "c.jpg"}, 4);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("`views_evenly` 4: the folder holds 3 images"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ViewsEvenly({"a.jpg"}, 0), InputError);
  EXPECT_THROW(ViewsEvenly({}, 0), InputError);
}

}  // namespace
}  // namespace panicle3d
