// `panicle3d batch` through the CLI on tiny simulated plants (600x400, 4 mm voxels, the
// simulator's truth masks instead of SegNet): resumable, atomic per plant, failures
// recorded without stopping the batch, identical clouds after a kill -9 and a re-run.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "panicle3d/batch/slurm.h"
#include "simulation_cache.h"
#include "test_support.h"

namespace panicle3d {
namespace {
namespace fs = std::filesystem;
using testing::Slurp;

const char* const kClouds[] = {"SRM.ply", "SSRM.ply", "PM.ply", "SPM.ply"};

// ROOT/<name>/{images, timestamps.txt, masks/panicle} copied from cached simulations,
// so a test may corrupt them.
fs::path MakePopulation(const fs::path& root, const std::vector<int>& seeds) {
  for (const int seed : seeds) {
    const fs::path sim = testing::TinyPlant(seed), plant = root / fmt::format("plant{:02}", seed);
    fs::create_directories(plant / "masks");
    fs::copy(sim / "images", plant / "images", fs::copy_options::recursive);
    fs::copy(sim / "masks" / "panicle", plant / "masks" / "panicle", fs::copy_options::recursive);
    fs::copy_file(sim / "timestamps.txt", plant / "timestamps.txt");
  }
  return testing::TinyPlant(seeds.front()) / "truth" / "rig.yml";
}

std::string BatchArguments(const fs::path& root, const fs::path& rig, const fs::path& out) {
  return fmt::format("-q batch --plants {} --rig {} --panicle-masks-subdir masks/panicle --out {} --voxel-mm 4 "
                     "--grid-dims 100,100,110 --grid-origin -200,-200,0 --seed-mm 12",
                     root.string(), rig.string(), out.string());
}

std::vector<std::string> CsvColumn(const fs::path& csv, const std::string& column) {
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  std::vector<std::string> names;
  std::stringstream hs(header);
  for (std::string c; std::getline(hs, c, ',');) names.push_back(c);
  const auto at = std::size_t(std::find(names.begin(), names.end(), column) - names.begin());
  std::vector<std::string> values;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string cell;
    for (std::size_t k = 0; k <= at && std::getline(ls, cell, ','); ++k) {
    }
    values.push_back(cell);
  }
  return values;
}

TEST(Batch, ComputesResumesAndRecordsFailuresWithoutStopping) {
  testing::ScratchDir scratch;
  const fs::path root = scratch / "plants", out = scratch / "out";
  const fs::path rig = MakePopulation(root, {1, 2, 3});
  fs::create_directories(root / "notes");                             // no images: not a plant
  testing::DamageJpeg(root / "plant02" / "images" / "view_004.jpg");  // still decodes, as garbage
  auto r = testing::RunCli(BatchArguments(root, rig, out), scratch.path());
  EXPECT_EQ(r.exit_code, 1) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("1 of 3 plants failed"), std::string::npos) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find("2 computed, 0 already complete, 1 failed"), std::string::npos) << r.stdout_text;
  EXPECT_EQ(CsvColumn(out / "summary.csv", "status"), (std::vector<std::string>{"done", "failed", "done"}));
  const std::string reason = nlohmann::json::parse(Slurp(out / "plant02.failed.json")).at("reason");
  EXPECT_NE(reason.find("view_004.jpg"), std::string::npos) << reason;
  EXPECT_NE(reason.find("corrupt or truncated JPEG data"), std::string::npos) << reason;
  EXPECT_FALSE(fs::exists(out / "plant02"));
  for (const std::string plant : {"plant01", "plant03"}) {
    for (const char* file : kClouds) EXPECT_TRUE(fs::exists(out / plant / file)) << plant << "/" << file;
    EXPECT_TRUE(fs::exists(out / plant / "manifest.json"));
  }
  for (const auto& entry : fs::directory_iterator(out)) {
    EXPECT_EQ(entry.path().filename().string().find(".partial"), std::string::npos) << entry.path();
  }
  const auto srm = CsvColumn(out / "summary.csv", "srm"), height = CsvColumn(out / "summary.csv", "height_mm");
  EXPECT_GT(std::stoi(srm[0]), 100);
  EXPECT_GT(std::stod(height[0]), 100.0);
  EXPECT_EQ(CsvColumn(out / "summary.csv", "parameters_hash")[0].size(), 64u);
  // The done plants' rows (the failed plant's quoted reason holds a comma, which this
  // test's simple CSV split does not read).
  const auto inconsistent = CsvColumn(out / "summary.csv", "inconsistent_views");
  EXPECT_EQ(inconsistent[0], "");
  EXPECT_EQ(inconsistent[2], "");
  // Panicles: the count per plant, and every panicle of the population with its plant.
  const auto counts = CsvColumn(out / "summary.csv", "panicle_count");
  const auto plant_of_panicle = CsvColumn(out / "panicles.csv", "plant");
  for (const std::size_t row : {0u, 2u}) {
    const std::string plant = row == 0 ? "plant01" : "plant03";
    const auto rows = std::count(plant_of_panicle.begin(), plant_of_panicle.end(), plant);
    EXPECT_EQ(std::to_string(rows), counts[row]) << plant;
    const std::string table = Slurp(out / plant / "panicles.csv");
    EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), rows + 1) << "header + one row per panicle";
  }
  EXPECT_EQ(std::count(plant_of_panicle.begin(), plant_of_panicle.end(), "plant02"), 0);
  const std::string plant01_srm = Slurp(out / "plant01" / "SRM.ply");

  // Re-run: complete plants are skipped, the broken one fails again.
  r = testing::RunCli(BatchArguments(root, rig, out), scratch.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stdout_text.find("0 computed, 2 already complete, 1 failed"), std::string::npos) << r.stdout_text;

  // Fixing the input recomputes only that plant and clears its failure record.
  fs::copy_file(testing::TinyPlant(2) / "images" / "view_004.jpg", root / "plant02" / "images" / "view_004.jpg",
                fs::copy_options::overwrite_existing);
  r = testing::RunCli(BatchArguments(root, rig, out), scratch.path());
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find("1 computed, 2 already complete, 0 failed"), std::string::npos) << r.stdout_text;
  EXPECT_FALSE(fs::exists(out / "plant02.failed.json"));
  EXPECT_EQ(Slurp(out / "plant01" / "SRM.ply"), plant01_srm);

  // A changed input file or parameter is recomputed.
  {
    std::ofstream append(root / "plant03" / "timestamps.txt", std::ios::app);
    append << "\n";
  }
  r = testing::RunCli(BatchArguments(root, rig, out), scratch.path());
  EXPECT_NE(r.stdout_text.find("1 computed, 2 already complete"), std::string::npos) << r.stdout_text;
  r = testing::RunCli(BatchArguments(root, rig, out) + " --min-directions 4", scratch.path());
  EXPECT_NE(r.stdout_text.find("3 computed, 0 already complete"), std::string::npos) << r.stdout_text;
  // The manifests hash resolved options: defaults spelled out, or a value spelled
  // differently, recompute nothing.
  r = testing::RunCli(BatchArguments(root, rig, out) + " --min-directions 4 --seed-mm 12.0 --min-sum 80 "
                                                       "--coarse-rule majority --memory-gb 2",
                      scratch.path());
  EXPECT_NE(r.stdout_text.find("0 computed, 3 already complete"), std::string::npos) << r.stdout_text << r.stderr_text;
  // A changed mask recomputes just its plant.
  {
    cv::Mat mask = cv::imread((root / "plant01" / "masks" / "panicle" / "view_003.png").string(), cv::IMREAD_GRAYSCALE);
    mask(cv::Rect(0, 0, 8, 8)) = 255;
    cv::imwrite((root / "plant01" / "masks" / "panicle" / "view_003.png").string(), mask);
  }
  r = testing::RunCli(BatchArguments(root, rig, out) + " --min-directions 4", scratch.path());
  EXPECT_NE(r.stdout_text.find("1 computed, 2 already complete"), std::string::npos) << r.stdout_text;

  // --collect rebuilds the same table from disk.
  fs::remove(out / "summary.csv");
  r = testing::RunCli(BatchArguments(root, rig, out) + " --min-directions 4 --collect", scratch.path());
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_EQ(CsvColumn(out / "summary.csv", "status"), (std::vector<std::string>{"done", "done", "done"}));
}

// The empty-booth photo is an input like the images: changing it recomputes every plant
// that used it, and nothing else.
TEST(Batch, AChangedBackgroundPhotoRecomputesThePlants) {
  testing::ScratchDir scratch;
  const fs::path root = scratch / "plants", out = scratch / "out", background = scratch / "booth.png";
  const fs::path rig = MakePopulation(root, {1, 2});
  cv::Mat booth(400, 600, CV_8UC3, cv::Scalar(0, 0, 0));
  ASSERT_TRUE(cv::imwrite(background.string(), booth));
  const std::string arguments =
      BatchArguments(root, rig, out) + " --method background --background " + background.string();
  auto r = testing::RunCli(arguments, scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find("2 computed, 0 already complete"), std::string::npos) << r.stdout_text;
  r = testing::RunCli(arguments, scratch.path());
  EXPECT_NE(r.stdout_text.find("0 computed, 2 already complete"), std::string::npos) << r.stdout_text;
  booth(cv::Rect(0, 0, 4, 4)) = cv::Scalar(9, 9, 9);
  ASSERT_TRUE(cv::imwrite(background.string(), booth));
  r = testing::RunCli(arguments, scratch.path());
  EXPECT_NE(r.stdout_text.find("2 computed, 0 already complete"), std::string::npos) << r.stdout_text;
  const nlohmann::json manifest = nlohmann::json::parse(Slurp(out / "plant01" / "manifest.json"));
  bool listed = false;
  for (const auto& entry : manifest.at("inputs")) listed = listed || entry.at("option") == "background";
  EXPECT_TRUE(listed) << manifest.dump();
}

TEST(Batch, KilledMidPlantThenRerunEqualsAnUninterruptedRun) {
  testing::ScratchDir scratch;
  const fs::path root = scratch / "plants", reference = scratch / "reference", out = scratch / "out";
  const fs::path rig = MakePopulation(root, {4, 5, 6});
  ASSERT_EQ(testing::RunCli(BatchArguments(root, rig, reference), scratch.path()).exit_code, 0);

  // Kill -9 the batch while its second plant is being computed.
  const std::string command = std::string(PANICLE3D_CLI_PATH) + " " + BatchArguments(root, rig, out);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", ("exec " + command + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(out / "logs" / "plant05.log") && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the batch finished before it could be killed";
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the child dies with it (PR_SET_PDEATHSIG)
  // Whatever is in place is complete: a plant folder exists only with its manifest.
  for (const std::string plant : {"plant04", "plant05", "plant06"}) {
    if (fs::exists(out / plant)) {
      EXPECT_TRUE(fs::exists(out / plant / "manifest.json")) << plant;
    }
  }

  const auto r = testing::RunCli(BatchArguments(root, rig, out), scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  for (const std::string plant : {"plant04", "plant05", "plant06"}) {
    for (const char* file : kClouds) {
      EXPECT_EQ(Slurp(out / plant / file), Slurp(reference / plant / file)) << plant << "/" << file;
    }
    EXPECT_EQ(Slurp(out / plant / "manifest.json"), Slurp(reference / plant / "manifest.json"));
  }
  for (const auto& entry : fs::directory_iterator(out)) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name.find(".partial") == std::string::npos && name.find(".old-") == std::string::npos) << name;
  }
}

TEST(Batch, TwoJobsGiveTheSameCloudsAsOne) {
  testing::ScratchDir scratch;
  const fs::path root = scratch / "plants";
  const fs::path rig = MakePopulation(root, {7, 8, 9});
  ASSERT_EQ(testing::RunCli(BatchArguments(root, rig, scratch / "one"), scratch.path()).exit_code, 0);
  const auto r = testing::RunCli(BatchArguments(root, rig, scratch / "two") + " --jobs 2", scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  for (const std::string plant : {"plant07", "plant08", "plant09"}) {
    for (const char* file : kClouds) {
      EXPECT_EQ(Slurp(scratch / "one" / plant / file), Slurp(scratch / "two" / plant / file)) << plant << file;
    }
  }
}

TEST(Batch, SlurmScriptRunsEachPlantAsAnArrayTask) {
  testing::ScratchDir scratch;
  const fs::path root = scratch / "plants", out = scratch / "out";
  const fs::path rig = MakePopulation(root, {1, 2});
  auto r = testing::RunCli(BatchArguments(root, rig, out) + " --slurm --no-submit --array-limit 1 --partition debug",
                           scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const std::string script = Slurp(out / "slurm" / "batch.sbatch");
  EXPECT_NE(script.find("#SBATCH --array=0-1%1"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --partition=debug"), std::string::npos) << script;
  EXPECT_NE(script.find("'plant01' 'plant02'"), std::string::npos) << script;
  // What Slurm would do: run the script once per array index.
  for (int task = 0; task < 2; ++task) {
    const std::string command = fmt::format("SLURM_ARRAY_TASK_ID={} bash {} >{} 2>&1", task,
                                            (out / "slurm" / "batch.sbatch").string(), (scratch / "task.log").string());
    EXPECT_EQ(std::system(command.c_str()), 0) << Slurp(scratch / "task.log");
  }
  r = testing::RunCli(BatchArguments(root, rig, out) + " --collect", scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_EQ(CsvColumn(out / "summary.csv", "status"), (std::vector<std::string>{"done", "done"}));
  // Nothing left to submit.
  r = testing::RunCli(BatchArguments(root, rig, out) + " --slurm --no-submit", scratch.path());
  EXPECT_NE(r.stdout_text.find("nothing to submit"), std::string::npos) << r.stdout_text;
  EXPECT_EQ(batch::ShellQuote("it's"), "'it'\\''s'");
}

TEST(Batch, BadInputIsOneLineAndWritesNothing) {
  testing::ScratchDir scratch;
  const fs::path root = scratch / "plants";
  const fs::path rig = MakePopulation(root, {1});
  fs::create_directories(scratch / "empty");
  struct Case {
    std::string arguments, expected;
  };
  const std::vector<Case> cases{
      {BatchArguments(root, rig, scratch / "out") + " --jobs 0", "--jobs: 0"},
      {BatchArguments(root, rig, scratch / "out") + " --sed-mm 3", "--sed-mm"},
      {BatchArguments(root, rig, scratch / "out") + " --images x", "batch sets this"},
      {BatchArguments(scratch / "empty", rig, scratch / "out"), "no sub-folder holds images"},
      {BatchArguments(root, scratch / "missing.yml", scratch / "out"), "missing.yml"},
      {BatchArguments(root, rig, scratch / "out") + " --model m.pt", "exactly one of"},
      {BatchArguments(root, rig, scratch / "out") + " --only-plant nobody", "nobody"},
      {BatchArguments(root, rig, root), "must not be the plants folder"},
  };
  for (const Case& c : cases) {
    const auto r = testing::RunCli(c.arguments, scratch.path());
    EXPECT_EQ(r.exit_code, 1) << c.arguments << "\n" << r.stderr_text;
    EXPECT_NE(r.stderr_text.find(c.expected), std::string::npos) << c.arguments << "\n" << r.stderr_text;
    EXPECT_EQ(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n'), 1) << r.stderr_text;
    EXPECT_FALSE(fs::exists(scratch / "out")) << c.arguments;
  }
}

}  // namespace
}  // namespace panicle3d
