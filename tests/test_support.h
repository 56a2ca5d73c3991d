#pragma once
// Helpers shared by the tests: a scratch folder per test and running the CLI.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace panicle3d::testing {

// A fresh folder under the system temp dir, removed when the object goes away.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "suite";
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    path_ = std::filesystem::temp_directory_path() / ("panicle3d-test-" + name + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Whole file, bytes as stored.
inline std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

inline std::filesystem::path WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// Fixture base: a fresh scratch folder `dir_` per test.
class ScratchTest : public ::testing::Test {
 protected:
  std::filesystem::path WriteText(const std::string& name, const std::string& text) const {
    return testing::WriteText(dir_ / name, text);
  }
  static std::string Slurp(const std::filesystem::path& path) { return testing::Slurp(path); }

  ScratchDir scratch_;
  const std::filesystem::path dir_ = scratch_.path();
};

struct CommandResult {
  int exit_code = -1;
  std::string stderr_text;
  std::string stdout_text;
};

// Runs `panicle3d <arguments>` with output captured.
inline CommandResult RunCli(const std::string& arguments, const std::filesystem::path& scratch) {
  const auto out = scratch / "cli.stdout", err = scratch / "cli.stderr";
  const std::string command =
      std::string(PANICLE3D_CLI_PATH) + " " + arguments + " >" + out.string() + " 2>" + err.string() + " </dev/null";
  const int status = std::system(command.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.stdout_text = Slurp(out);
  result.stderr_text = Slurp(err);
  return result;
}

// Damages a JPEG as a card or a copy does: `count` bytes of its entropy-coded data, from
// `from` (a share of the file, past its header), overwritten with seeded random values,
// and the 64 bytes after them lost. No marker is made (no 0xFF is written or joined to
// the next byte), so the file still decodes, as garbage from there on, and the lost bytes
// leave its last blocks without data, which libjpeg reports only as a warning.
inline void DamageJpeg(const std::filesystem::path& path, unsigned seed = 3, int count = 200, double from = 0.25) {
  std::string bytes = Slurp(path);
  std::mt19937 random(seed);
  const std::size_t start = std::size_t(from * double(bytes.size()));
  std::uniform_int_distribution<std::size_t> at(start, bytes.size() - 80);
  std::uniform_int_distribution<int> value(0, 0xFE);
  auto is_ff = [&](std::size_t i) { return static_cast<unsigned char>(bytes[i]) == 0xFF; };
  for (int k = 0; k < count;) {
    const std::size_t i = at(random);
    if (is_ff(i) || is_ff(i - 1)) continue;
    bytes[i] = static_cast<char>(value(random));
    ++k;
  }
  std::size_t cut = bytes.size() - 80;
  while (is_ff(cut - 1)) --cut;  // a kept 0xFF would join the byte after the gap into a marker
  bytes.erase(cut, 64);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

}  // namespace panicle3d::testing
