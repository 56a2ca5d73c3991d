// The report stage without a browser: thinning and packing of the clouds, HTML and JSON
// escaping, the size bound at paper scale, determinism, and bad folders.
#include <cstring>

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "panicle3d/core/error.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/report/cloud_payload.h"
#include "panicle3d/report/html.h"
#include "panicle3d/report/plant_report.h"
#include "panicle3d/report/rebuild.h"
#include "panicle3d/report/view_strip.h"
#include "test_support.h"

namespace panicle3d::report {
namespace {
namespace fs = std::filesystem;

PointCloud Line(std::size_t n, float step_mm, bool colours) {
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.points.emplace_back(float(i % 1000) * step_mm, float(i / 1000) * step_mm, 0.5f * float(i % 7));
    if (colours) c.colors.push_back({std::uint8_t(i % 256), 100, 50});
  }
  return c;
}

std::vector<std::uint8_t> Decode(const std::string& text) {
  static const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<std::uint8_t> out;
  unsigned bits = 0, value = 0;
  for (const char c : text) {
    if (c == '=') break;
    value = (value << 6) | unsigned(alphabet.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(std::uint8_t((value >> bits) & 0xFF));
    }
  }
  return out;
}

TEST(ReportPayload, EvenSampleSpreadsOverTheWholeCloud) {
  EXPECT_EQ(EvenSample(10, 20).size(), 10u) << "never more than there are";
  const std::vector<std::size_t> rows = EvenSample(1000, 4);
  EXPECT_EQ(rows, (std::vector<std::size_t>{0, 250, 500, 750}));
}

TEST(ReportPayload, CloudsAreThinnedToTheBudgetInProportionAndDecodeToTheirPositions) {
  const PointCloud big = Line(30000, 1.0f, true), small = Line(10000, 1.0f, false);
  PointCloud with_ids = Line(10000, 1.0f, false);
  with_ids.scalars.push_back({"panicle", PlyScalarType::kInt, std::vector<double>(10000, 7.0)});
  const PackedClouds packed = PackClouds(
      {{"A", &big, true, "", false}, {"B", &small, true, "#ffffff", false}, {"C", &with_ids, false, "", true}}, 5000);
  EXPECT_EQ(packed.total, 50000u);
  EXPECT_LE(packed.shown, 5000u);
  EXPECT_EQ(packed.specs[0]["shown"], 3000);
  EXPECT_EQ(packed.specs[1]["shown"], 1000);
  EXPECT_TRUE(packed.specs[2]["has_panicle"].get<bool>());
  // Cloud A: positions (uint16 x 3), then colours; every decoded point within half a step.
  const std::vector<std::uint8_t> a = Decode(packed.base64[0]);
  ASSERT_EQ(a.size(), 3000u * 9);
  const std::vector<std::size_t> rows = EvenSample(30000, 3000);
  for (std::size_t j = 0; j < rows.size(); j += 97) {
    for (int axis = 0; axis < 3; ++axis) {
      std::uint16_t q;
      std::memcpy(&q, &a[6 * j + 2 * std::size_t(axis)], 2);
      const double mm = packed.origin_mm[axis] + q * packed.step_mm;
      EXPECT_NEAR(mm, big.points[rows[j]][axis], packed.step_mm / 2 + 1e-6);
    }
    EXPECT_EQ(a[6 * 3000 + 3 * j], big.colors[rows[j]][0]);
  }
  // Cloud C: positions, then the panicle ids as uint16.
  const std::vector<std::uint8_t> c = Decode(packed.base64[2]);
  ASSERT_EQ(c.size(), 1000u * 8);
  std::uint16_t id;
  std::memcpy(&id, &c[6 * 1000 + 2 * 500], 2);
  EXPECT_EQ(id, 7);
}

TEST(ReportHtml, TextAndJsonCannotBreakOutOfThePage) {
  EXPECT_EQ(Escape("<a href=\"x\">&'"), "&lt;a href=&quot;x&quot;&gt;&amp;&#39;");
  const std::string evil = "<!--<script></script><script>alert(1)</script>&amp;";
  const std::string json = ScriptJson({{"warning", evil}, {"nan", std::nan("")}});
  EXPECT_EQ(json.find_first_of("<>&"), std::string::npos) << json;
  EXPECT_EQ(nlohmann::json::parse(json)["warning"], evil);
  EXPECT_TRUE(nlohmann::json::parse(json)["nan"].is_null());
  EXPECT_EQ(Base64("panicle", 7), "cGFuaWNsZQ==");
  EXPECT_EQ(Number(std::nan(""), 2), "");
}

// Paper-scale clouds (a 1 mm plant: millions of SRM voxels) stay within the viewer's
// budget and the page within 20 MB.
TEST(ReportHtml, PaperScaleCloudsKeepThePageSmall) {
  const PointCloud srm = Line(3000000, 1.0f, false), ssrm = Line(900000, 1.0f, true);
  PointCloud pm = Line(400000, 1.0f, false), spm = Line(150000, 1.0f, true);
  pm.scalars.push_back({"panicle", PlyScalarType::kInt, std::vector<double>(pm.points.size(), 3.0)});
  spm.scalars.push_back({"panicle", PlyScalarType::kInt, std::vector<double>(spm.points.size(), 3.0)});
  PlantReportData data;
  data.title = "paper";
  data.report = {{"command", "run"}, {"warnings", {"a warning"}}};
  data.srm = &srm;
  data.ssrm = &ssrm;
  data.pm = &pm;
  data.spm = &spm;
  ReportResult r;
  const std::string html = PlantReportHtml(data, {}, &r);
  EXPECT_EQ(r.points_total, 4450000u);
  EXPECT_LE(r.points_shown, 500000u);
  EXPECT_GE(r.points_shown, 499990u);
  EXPECT_LE(html.size(), 20u << 20);
  EXPECT_NE(html.find("id=\"decimated\""), std::string::npos) << "the page says it thinned the clouds";
  EXPECT_NE(html.find("a warning"), std::string::npos);
  // Nothing is fetched (three.js itself names URLs in strings; the browser tests check
  // what a page actually requests).
  for (const char* fetch : {"src=\"http", "href=\"http", "src=\"//", "<link"}) {
    EXPECT_EQ(html.find(fetch), std::string::npos) << fetch;
  }
}

// A grey photo with a plant rectangle and a panicle square inside it: the strip's image
// is `view_width` wide, the panicle tinted magenta, the plant's outline drawn, and a view
// whose photo is gone gives a note instead of an image.
TEST(ReportStrip, ViewsAreSmallWithTheirMasksOverlaid) {
  testing::ScratchDir scratch;
  cv::Mat photo(800, 1200, CV_8UC3, cv::Scalar(40, 40, 40)), plant(800, 1200, CV_8UC1, cv::Scalar(0));
  cv::Mat panicle = plant.clone();
  cv::rectangle(plant, cv::Rect(300, 200, 600, 400), cv::Scalar(255), cv::FILLED);
  cv::rectangle(panicle, cv::Rect(500, 300, 200, 200), cv::Scalar(255), cv::FILLED);
  WriteImage(scratch / "view.jpg", photo);
  WriteMask(scratch / "silhouette.png", plant);
  WriteMask(scratch / "panicle.png", panicle);
  ReportOptions o;
  o.view_width = 300;
  const std::vector<StripImage> strip =
      RenderStrip({{"view.jpg", scratch / "view.jpg", scratch / "silhouette.png", scratch / "panicle.png"},
                   {"gone.jpg", scratch / "gone.jpg", {}, {}}},
                  o);
  ASSERT_EQ(strip.size(), 2u);
  EXPECT_EQ(strip[0].width, 300);
  EXPECT_EQ(strip[0].height, 200);
  EXPECT_TRUE(strip[0].note.empty()) << strip[0].note;
  const std::vector<std::uint8_t> jpeg = Decode(strip[0].jpeg_base64);
  const cv::Mat image = cv::imdecode(jpeg, cv::IMREAD_COLOR);
  ASSERT_EQ(image.size(), cv::Size(300, 200));
  const cv::Vec3b centre = image.at<cv::Vec3b>(100, 150), background = image.at<cv::Vec3b>(20, 20);
  EXPECT_GT(centre[0], 120) << "panicle tinted magenta (blue and red high, green low)";
  EXPECT_GT(centre[2], 120);
  EXPECT_LT(centre[1], 60);
  EXPECT_NEAR(background[1], 40, 8) << "outside the plant the photo is unchanged";
  int cyan = 0;  // across the plant's top edge (y 200/4): blue and green high, red low
  for (int y = 46; y <= 54; ++y) {
    const cv::Vec3b p = image.at<cv::Vec3b>(y, 115);
    if (p[2] < 80) cyan = std::max(cyan, std::min(int(p[0]), int(p[1])));
  }
  EXPECT_GT(cyan, 100) << "the silhouette's outline is drawn in cyan";
  EXPECT_TRUE(strip[1].jpeg_base64.empty());
  EXPECT_NE(strip[1].note.find("gone.jpg"), std::string::npos) << strip[1].note;
}

TEST(ReportCli, RejectsAFolderThatIsNeitherARunNorABatch) {
  testing::ScratchDir scratch;
  fs::create_directories(scratch / "empty");
  testing::CommandResult r = testing::RunCli("report " + (scratch / "empty").string(), scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("neither report.json"), std::string::npos) << r.stderr_text;
  EXPECT_EQ(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n'), 1) << r.stderr_text;
  EXPECT_FALSE(fs::exists(scratch / "empty" / "report.html"));

  testing::WriteText(scratch / "empty" / "report.json", R"({"command": "reconstruct"})");
  r = testing::RunCli("report " + (scratch / "empty").string(), scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("not a report of `panicle3d run`"), std::string::npos) << r.stderr_text;
  EXPECT_FALSE(fs::exists(scratch / "empty" / "report.html"));

  testing::WriteText(scratch / "empty" / "summary.json", "{\"plants\": 3");
  r = testing::RunCli("report " + (scratch / "empty").string(), scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("summary.json: not JSON"), std::string::npos) << r.stderr_text;

  testing::WriteText(scratch / "empty" / "summary.json", R"({"plants": [5]})");
  r = testing::RunCli("report " + (scratch / "empty").string(), scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("a plant entry is not"), std::string::npos) << r.stderr_text;
  fs::remove(scratch / "empty" / "summary.json");
  testing::WriteText(scratch / "empty" / "report.json", "[]");
  r = testing::RunCli("report " + (scratch / "empty").string(), scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("not a report of `panicle3d run`"), std::string::npos) << r.stderr_text;
  EXPECT_FALSE(fs::exists(scratch / "empty" / "report.html"));

  r = testing::RunCli("report " + (scratch / "missing").string(), scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("no such folder"), std::string::npos) << r.stderr_text;
  r = testing::RunCli("report " + (scratch / "empty").string() + " --max-points 10", scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("--max-points"), std::string::npos) << r.stderr_text;
}

}  // namespace
}  // namespace panicle3d::report
