// report.html of a small run and of a small batch, loaded from file:// in headless
// Chromium (tests/browser/headless_chromium.h): no console error, no request off the
// disk, the viewer draws the clouds' points, the screenshot shows the plant, panicles
// highlight on click, and the batch table sorts and filters.
#include <cstdlib>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "headless_chromium.h"
#include "panicle3d/core/image_io.h"
#include "panicle3d/core/ply.h"
#include "panicle3d/traits/panicle_table.h"
#include "simulation_cache.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;

// Tall enough for the panicles at the top of the plant.
const char kGrid[] = "--voxel-mm 4 --grid-dims 150,150,250 --grid-origin -300,-300,0 --seed-mm 12";

// Skips, naming the reason, where Chromium cannot start, unless the suite is told a browser
// must be there (scripts/test.sh sets PANICLE3D_REQUIRE_BROWSER=1).
class ReportBrowser : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string reason = browser::Unavailable();
    if (reason.empty()) return;
    if (std::getenv("PANICLE3D_REQUIRE_BROWSER") != nullptr) FAIL() << reason;
    GTEST_SKIP() << reason;
  }

  static void ExpectOnlyLocalRequests(const browser::HeadlessChromium& page) {
    EXPECT_TRUE(page.errors().empty()) << ::testing::PrintToString(page.errors());
    for (const std::string& url : page.requested_urls()) {
      EXPECT_TRUE(url.rfind("file://", 0) == 0 || url.rfind("data:", 0) == 0)
          << "the page asked the network for " << url;
    }
  }
};

// The viewer's pixels from a screenshot: their spread, and the share that differ from the
// viewer's background.
void ExpectPlantDrawn(const std::vector<unsigned char>& png, const nlohmann::json& rect) {
  const cv::Mat shot = cv::imdecode(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(shot.empty());
  const cv::Rect box(rect[0].get<int>(), rect[1].get<int>(), rect[2].get<int>(), rect[3].get<int>());
  const cv::Mat viewer = shot(box & cv::Rect(0, 0, shot.cols, shot.rows));
  cv::Scalar mean, sd;
  cv::meanStdDev(viewer, mean, sd);
  EXPECT_GT(sd[0] + sd[1] + sd[2], 10.0) << "the viewer is blank";
  cv::Mat background;  // the clear colour #15181c, as BGR
  cv::inRange(viewer, cv::Scalar(0x1c - 4, 0x18 - 4, 0x15 - 4), cv::Scalar(0x1c + 4, 0x18 + 4, 0x15 + 4), background);
  const double drawn = 1.0 - cv::countNonZero(background) / double(viewer.total());
  EXPECT_GT(drawn, 0.005) << "too few pixels of the plant";
  EXPECT_LT(drawn, 0.9) << "the viewer is filled: the plant is not framed";
}

// Pixels of the viewer in the grey (70, 70, 70) that a highlight gives the other panicles.
int GreyPixels(const std::vector<unsigned char>& png, const nlohmann::json& rect) {
  const cv::Mat shot = cv::imdecode(png, cv::IMREAD_COLOR);
  const cv::Rect box(rect[0].get<int>(), rect[1].get<int>(), rect[2].get<int>(), rect[3].get<int>());
  cv::Mat grey;
  cv::inRange(shot(box & cv::Rect(0, 0, shot.cols, shot.rows)), cv::Scalar(64, 64, 64), cv::Scalar(76, 76, 76), grey);
  return cv::countNonZero(grey);
}

TEST_F(ReportBrowser, RunReportDrawsThePlantAndHighlightsAPanicle) {
  testing::ScratchDir scratch;
  const fs::path plant = testing::TinyPlant(2), out = scratch / "run";
  const testing::CommandResult run = testing::RunCli(
      fmt::format("-q run --images {} --rig {} --timestamps {} --panicle-masks {} --out {} {}",
                  (plant / "images").string(), (plant / "truth" / "rig.yml").string(),
                  (plant / "timestamps.txt").string(), (plant / "masks" / "panicle").string(), out.string(), kGrid),
      scratch.path());
  ASSERT_EQ(run.exit_code, 0) << run.stderr_text;
  ASSERT_TRUE(fs::exists(out / "report.html"));
  const std::size_t ssrm = ReadPly(out / "SSRM.ply").points.size(), pm = ReadPly(out / "PM.ply").points.size();
  const std::size_t srm = ReadPly(out / "SRM.ply").points.size();
  const std::vector<traits::PanicleTraits> panicles = traits::ReadPanicleTable(out / "panicles.csv");
  ASSERT_GT(pm, 0u);
  ASSERT_FALSE(panicles.empty());

  browser::HeadlessChromium page(1280, 1000);
  page.Open("file://" + (out / "report.html").string(), "document.body.dataset.ready === '1'");
  EXPECT_EQ(page.Evaluate("Number(viewer.dataset.pointsDrawn)"), double(ssrm + pm)) << "SSRM and PM are shown";
  ExpectPlantDrawn(
      page.Screenshot(),
      page.Evaluate("(r => [r.x, r.y, r.width, r.height].map(Math.round))(viewer.getBoundingClientRect())"));
  page.Evaluate("document.querySelector('input[data-cloud=SRM]').click()");
  EXPECT_EQ(page.Evaluate("Number(viewer.dataset.pointsDrawn)"), double(srm + ssrm + pm)) << "SRM toggled on";
  EXPECT_EQ(page.Evaluate("document.querySelectorAll('#panicles tbody tr').length"), double(panicles.size()));
  // A click on a panicle's row greys the others in the viewer; a second click undoes it.
  const std::string viewer_box = "(r => [r.x, r.y, r.width, r.height].map(Math.round))(viewer.getBoundingClientRect())";
  const auto grey_pixels = [&] { return GreyPixels(page.Screenshot(), page.Evaluate(viewer_box)); };
  const int grey_before = grey_pixels();
  page.Evaluate("document.querySelector('tr[data-panicle=\"1\"]').click()");
  EXPECT_EQ(page.Evaluate("viewer.dataset.selectedPanicle"), "1");
  EXPECT_EQ(page.Evaluate("document.querySelectorAll('tr.selected').length"), 1.0);
  const int grey_selected = grey_pixels();
  EXPECT_GT(grey_selected, grey_before + 200) << "the other panicles are greyed";
  page.Evaluate("document.querySelector('tr[data-panicle=\"1\"]').click()");
  EXPECT_EQ(page.Evaluate("viewer.dataset.selectedPanicle"), "0");
  EXPECT_LT(grey_pixels(), grey_before + 50) << "their colours are back";
  EXPECT_EQ(page.Evaluate("[...document.querySelectorAll('#views img')].filter(i => i.naturalWidth > 0).length"), 6.0)
      << "six voting views, each decoded";
  EXPECT_EQ(page.Evaluate("document.getElementById('decimated')"), nullptr) << "a small plant is not thinned";
  EXPECT_EQ(page.Evaluate("document.querySelector('h1').textContent"), plant.filename().string())
      << "named after the plant folder that holds images/";
  ExpectOnlyLocalRequests(page);

  // `panicle3d report` rebuilds the page, the same for the same folder, and the same as the
  // run's but for the stage `report` (docs/formats.md#report-html).
  const std::string by_run = testing::Slurp(out / "report.html");
  ASSERT_EQ(testing::RunCli("-q report " + out.string(), scratch.path()).exit_code, 0);
  const std::string first = testing::Slurp(out / "report.html");
  const auto part = [](const std::string& html, const std::string& from, const std::string& to) {
    const std::size_t a = html.find(from);
    return a == std::string::npos ? std::string() : html.substr(a, html.find(to, a) - a);
  };
  for (const char* id :
       {"<table id=\"panicles\">", "<div class=\"strip\"", "<script type=\"application/octet-stream\""}) {
    EXPECT_FALSE(part(by_run, id, "</section>").empty()) << id;
    EXPECT_EQ(part(by_run, id, "</section>"), part(first, id, "</section>")) << id;
  }
  ASSERT_EQ(testing::RunCli("-q report " + out.string(), scratch.path()).exit_code, 0);
  EXPECT_EQ(testing::Slurp(out / "report.html"), first);

  // Photos that have moved since the run: the page still has everything else and says why
  // the views are missing.
  nlohmann::json report = nlohmann::json::parse(testing::Slurp(out / "report.json"));
  report["options"]["images"] = (scratch / "moved").string();
  testing::WriteText(out / "report.json", report.dump());
  const testing::CommandResult moved = testing::RunCli("report " + out.string(), scratch.path());
  ASSERT_EQ(moved.exit_code, 0) << moved.stderr_text;
  EXPECT_NE(moved.stderr_text.find("view not shown"), std::string::npos) << moved.stderr_text;
  page.Open("file://" + (out / "report.html").string(), "document.body.dataset.ready === '1'");
  EXPECT_EQ(page.Evaluate("document.querySelectorAll('#views img').length"), 0.0);
  EXPECT_NE(page.Evaluate("document.getElementById('warnings').textContent").get<std::string>().find("moved"),
            std::string::npos);
  EXPECT_EQ(page.Evaluate("Number(viewer.dataset.pointsDrawn)"), double(ssrm + pm));
  ExpectOnlyLocalRequests(page);

  // A report.json whose fields have the wrong type: a one-line input error, the page kept.
  const std::string kept = testing::Slurp(out / "report.html");
  report["traits"] = nlohmann::json::array({1, 2});
  testing::WriteText(out / "report.json", report.dump());
  const testing::CommandResult odd = testing::RunCli("report " + out.string(), scratch.path());
  EXPECT_EQ(odd.exit_code, 1);
  EXPECT_NE(odd.stderr_text.find("report.json: unexpected content"), std::string::npos) << odd.stderr_text;
  EXPECT_EQ(testing::Slurp(out / "report.html"), kept);
}

TEST_F(ReportBrowser, BatchReportListsEveryPlantSortsAndFilters) {
  testing::ScratchDir scratch;
  const fs::path root = scratch / "plants", out = scratch / "out";
  for (const int seed : {2, 3, 4, 5}) {
    const fs::path sim = testing::TinyPlant(seed), p = root / fmt::format("plant{:02}", seed);
    fs::create_directories(p / "masks");
    fs::copy(sim / "images", p / "images", fs::copy_options::recursive);
    fs::copy(sim / "masks" / "panicle", p / "masks" / "panicle", fs::copy_options::recursive);
    fs::copy_file(sim / "timestamps.txt", p / "timestamps.txt");
  }
  testing::DamageJpeg(ListImages(root / "plant05" / "images").front());  // a plant that fails, with its reason
  const testing::CommandResult batch = testing::RunCli(
      fmt::format("-q batch --plants {} --rig {} --panicle-masks-subdir masks/panicle --out {} {}", root.string(),
                  (testing::TinyPlant(2) / "truth" / "rig.yml").string(), out.string(), kGrid),
      scratch.path());
  ASSERT_EQ(batch.exit_code, 1) << "one plant failed: " << batch.stderr_text;
  ASSERT_TRUE(fs::exists(out / "report.html"));

  browser::HeadlessChromium page(1280, 1000);
  page.Open("file://" + (out / "report.html").string(), "document.body.dataset.ready === '1'");
  EXPECT_EQ(page.Evaluate("document.querySelectorAll('#plants tbody tr').length"), 4.0);
  EXPECT_EQ(page.Evaluate("document.getElementById('failed').dataset.failed"), "1");
  EXPECT_NE(page.Evaluate("document.getElementById('failed').textContent").get<std::string>().find("plant05"),
            std::string::npos);
  EXPECT_EQ(page.Evaluate("document.querySelectorAll('#plants a[href$=\"/report.html\"]').length"), 3.0);
  for (const char* p : {"plant02", "plant03", "plant04"}) EXPECT_TRUE(fs::exists(out / p / "report.html")) << p;

  // Sorting by a column orders the rows by it, ascending then descending, with the failed
  // plant (no value) last both ways.
  const std::string column =
      "[...document.querySelectorAll('#plants th')].findIndex(h => h.textContent === 'height_mm')";
  const std::string values =
      "[...document.querySelectorAll('#plants tbody tr')].map(r => r.cells[" + column + "].dataset.value)";
  page.Evaluate("document.querySelectorAll('#plants th')[" + column + "].click()");
  nlohmann::json sorted = page.Evaluate(values);
  ASSERT_EQ(sorted.size(), 4u);
  EXPECT_LE(std::stod(sorted[0].get<std::string>()), std::stod(sorted[1].get<std::string>()));
  EXPECT_LE(std::stod(sorted[1].get<std::string>()), std::stod(sorted[2].get<std::string>()));
  EXPECT_EQ(sorted[3], "");
  page.Evaluate("document.querySelectorAll('#plants th')[" + column + "].click()");
  sorted = page.Evaluate(values);
  EXPECT_GE(std::stod(sorted[0].get<std::string>()), std::stod(sorted[2].get<std::string>()));
  EXPECT_EQ(sorted[3], "");

  page.Evaluate(
      "(s => { s.value = 'failed'; s.dispatchEvent(new Event('change')); })(document.getElementById('status-filter'))");
  EXPECT_EQ(page.Evaluate("document.getElementById('plants').dataset.shownRows"), "1");
  EXPECT_EQ(page.Evaluate("document.querySelectorAll('#histograms svg').length").get<int>() >= 5, true);
  page.Evaluate(
      "(s => { s.value = 'height_mm'; s.dispatchEvent(new Event('change')); })(document.getElementById('scatter-y'))");
  EXPECT_EQ(page.Evaluate("document.getElementById('scatter').dataset.points"), "3") << "the three plants done";
  const cv::Mat shot = cv::imdecode(page.Screenshot(), cv::IMREAD_COLOR);
  cv::Scalar mean, sd;
  cv::meanStdDev(shot, mean, sd);
  EXPECT_GT(sd[0], 10.0) << "the page is blank";
  ExpectOnlyLocalRequests(page);
}

// A batch with nothing done (every plant failed, names a browser could misread): the page
// still loads without an error, lists the reasons, links nothing and plots nothing.
TEST_F(ReportBrowser, BatchOfFailedPlantsShowsTheirReasons) {
  testing::ScratchDir scratch;
  const nlohmann::json summary = {
      {"plants_root", "/plants"},
      {"done", 0},
      {"failed", 2},
      {"plants",
       {{{"plant", "<!--<script>"}, {"status", "failed"}, {"reason", "images/a.jpg: corrupt JPEG data"}},
        {{"plant", "javascript:alert(1)"}, {"status", "failed"}, {"reason", "no silhouettes </script>"}}}}};
  testing::WriteText(scratch / "summary.json", summary.dump());
  const testing::CommandResult r = testing::RunCli("report " + scratch.path().string(), scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  browser::HeadlessChromium page(1280, 900);
  page.Open("file://" + (scratch / "report.html").string(), "document.body.dataset.ready === '1'");
  EXPECT_EQ(page.Evaluate("document.querySelectorAll('#plants tbody tr').length"), 2.0);
  EXPECT_EQ(page.Evaluate("document.getElementById('failed').dataset.failed"), "2");
  EXPECT_NE(page.Evaluate("document.getElementById('failed').textContent").get<std::string>().find("</script>"),
            std::string::npos);
  EXPECT_EQ(page.Evaluate("document.querySelectorAll('#plants a').length"), 0.0);
  EXPECT_EQ(page.Evaluate("document.getElementById('scatter').dataset.points"), "0");
  ExpectOnlyLocalRequests(page);
}

}  // namespace
}  // namespace panicle3d
