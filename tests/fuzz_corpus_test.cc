// Replays the libFuzzer regression corpus (fuzz/corpus/<target>/) through the readers
// exactly as the fuzz targets drive them (fuzz/fuzz_readers.h), in the normal build, so
// every test run (and its sanitizers) re-checks the seeds and past crash reproducers.
// File names carry the expectation: valid_* must be accepted by every reader of the
// target, invalid_* must be rejected with InputError by its first reader, anything else
// (inputs the fuzzer found interesting) may go either way. A past crash reproducer is
// named valid_ or invalid_ by what the fixed reader does with it. In all cases a rejection is
// an InputError whose message is one line naming the file.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fuzz_readers.h"

namespace panicle3d::fuzz {
namespace {

namespace fs = std::filesystem;

struct Reader {
  const char* name;
  std::function<void(const fs::path&)> read;
};

struct Target {
  const char* name;
  std::vector<Reader> readers;
};

const std::vector<Target>& Targets() {
  static const std::vector<Target> targets = {
      {"ply", {{"ReadPly", ReadPlyChecked}}},
      {"camera_yml", {{"ReadCameraYaml", ReadCameraYmlChecked}}},
      {"rig_yml", {{"ReadRigYaml", ReadRigYmlChecked}}},
      {"timestamps", {{"ReadTimestamps", ReadTimestampsChecked}, {"ReadAnglesFile", ReadAnglesChecked}}},
      {"jpeg", {{"ReadImage", ReadImageChecked}, {"ReadExifCaptureTime", ReadExifChecked}}},
  };
  return targets;
}

void PrintTo(const Target& t, std::ostream* os) { *os << t.name; }

class FuzzCorpus : public ::testing::TestWithParam<Target> {};

TEST_P(FuzzCorpus, EveryFileParsesOrIsAOneLineInputError) {
  const Target& target = GetParam();
  const fs::path dir = fs::path(PANICLE3D_FUZZ_CORPUS_DIR) / target.name;
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  int valid = 0, invalid = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const fs::path& path = entry.path();
    const std::string file = path.filename().string();
    EXPECT_LE(fs::file_size(path), 8192u) << file << ": keep the corpus small (scripts/fuzz uses -max_len=8192)";
    const bool must_parse = file.rfind("valid_", 0) == 0;
    const bool must_fail = file.rfind("invalid_", 0) == 0;
    valid += must_parse;
    invalid += must_fail;
    for (std::size_t r = 0; r < target.readers.size(); ++r) {
      const Reader& reader = target.readers[r];
      SCOPED_TRACE(file + " through " + reader.name);
      bool accepted = false;
      try {
        reader.read(path);
        accepted = true;
      } catch (const InputError& e) {
        const std::string message = e.what();
        EXPECT_TRUE(IsOneLine(message)) << "[" << message << "]";
        EXPECT_NE(message.find(path.string()), std::string::npos) << message;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "not an InputError: " << e.what();
      }
      if (must_parse) {
        EXPECT_TRUE(accepted) << "valid_ files must be accepted";
      }
      if (must_fail && r == 0) {
        EXPECT_FALSE(accepted) << "invalid_ files must be rejected";
      }
    }
  }
  // A corpus that lost its seeds or reproducers would make this test vacuous.
  EXPECT_GE(valid, 2) << dir;
  EXPECT_GE(invalid, 1) << dir;
}

INSTANTIATE_TEST_SUITE_P(Readers, FuzzCorpus, ::testing::ValuesIn(Targets()),
                         [](const ::testing::TestParamInfo<Target>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace panicle3d::fuzz
