// The declarative options layer: one declaration gives the default, the range check, the
// JSON in both directions and the text parsing the CLI uses.
#include <cstdio>

#include <gtest/gtest.h>

#include "panicle3d/core/options.h"
#include "panicle3d/pipeline/run.h"

namespace panicle3d {
namespace {

struct ToyOptions {
  enum class Mode { kFast, kExact };
  int count = 3;
  double share = 0.25;
  bool verbose = false;
  Mode mode = Mode::kExact;
  std::filesystem::path input;
  std::vector<std::string> names;
  Eigen::Vector3d origin{1, 2, 3};

  void Declare(OptionSet& set) {
    set.Int("count", &count, "how many").Range(1, 10);
    set.Number("share", &share, "a share").Min(0, true).Max(1);
    set.Flag("verbose", &verbose, "talk").NoEffectOnOutput();
    set.Enum("mode", &mode, {{Mode::kFast, "fast"}, {Mode::kExact, "exact"}}, "how");
    set.Path("input", &input, PathRole::kInputFile, "a file");
    set.TextList("names", &names, "some names");
    set.Vector("origin", &origin, "a point");
  }
};

TEST(Options, DefaultsComeFromADefaultConstructedStruct) {
  ToyOptions toy;
  toy.count = 7;
  const OptionSet set = OptionSet::Declared(&toy);
  EXPECT_EQ(set.Find("count")->default_value, 3);
  EXPECT_EQ(set.Find("count")->get(), 7);
  EXPECT_EQ(set.Find("mode")->default_value, "exact");
  EXPECT_EQ(set.Find("origin")->default_value, nlohmann::json({1.0, 2.0, 3.0}));
  EXPECT_FALSE(set.Find("verbose")->affects_output);
  EXPECT_TRUE(set.Find("count")->affects_output);
}

TEST(Options, RangesAreCheckedAndNameTheOption) {
  ToyOptions toy;
  EXPECT_NO_THROW(CheckDeclaredRanges(toy));
  toy.share = 0;  // the lower bound is open
  try {
    CheckDeclaredRanges(toy);
    FAIL() << "share 0 accepted";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.option(), "share");
    EXPECT_NE(std::string(e.what()).find("(0, 1]"), std::string::npos) << e.what();
  }
  toy.share = 1;  // the upper bound is closed
  EXPECT_NO_THROW(CheckDeclaredRanges(toy));
  toy.count = 11;
  EXPECT_THROW(CheckDeclaredRanges(toy), OptionError);
}

TEST(Options, JsonRoundTripRestoresEveryField) {
  ToyOptions a;
  a.count = 9;
  a.share = 0.5;
  a.verbose = true;
  a.mode = ToyOptions::Mode::kFast;
  a.input = "/data/x.txt";
  a.names = {"p", "q"};
  a.origin = {-1.5, 0, 2};
  const nlohmann::json j = OptionsToJson(a);
  ToyOptions b;
  OptionSet set = OptionSet::Declared(&b);
  set.FromJson(j, "test");
  EXPECT_EQ(OptionsToJson(b), j);
  EXPECT_EQ(b.mode, ToyOptions::Mode::kFast);
  EXPECT_EQ(b.names, (std::vector<std::string>{"p", "q"}));
  EXPECT_EQ(b.origin, Eigen::Vector3d(-1.5, 0, 2));
}

TEST(Options, JsonOfTheWrongShapeIsRejected) {
  ToyOptions toy;
  OptionSet set = OptionSet::Declared(&toy);
  EXPECT_THROW(set.FromJson({{"count", 2.5}}, "f.json"), OptionError);
  EXPECT_THROW(set.FromJson({{"mode", "slow"}}, "f.json"), OptionError);
  EXPECT_THROW(set.FromJson({{"origin", {1, 2}}}, "f.json"), OptionError);
  try {
    set.FromJson({{"colour", 1}}, "f.json");
    FAIL() << "unknown option accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("f.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("colour"), std::string::npos);
  }
}

TEST(Options, ParsesCommandLineText) {
  ToyOptions toy;
  OptionSet set = OptionSet::Declared(&toy);
  auto option = [&](const char* name) {
    return std::find_if(set.options().begin(), set.options().end(), [&](const Option& o) { return o.name == name; });
  };
  option("count")->Parse("4");
  option("share")->Parse("1e-1");
  option("mode")->Parse("fast");
  option("names")->Parse("a,b,c");
  option("origin")->Parse("-512,-512,0");
  EXPECT_EQ(toy.count, 4);
  EXPECT_DOUBLE_EQ(toy.share, 0.1);
  EXPECT_EQ(toy.mode, ToyOptions::Mode::kFast);
  EXPECT_EQ(toy.names.size(), 3u);
  EXPECT_EQ(toy.origin, Eigen::Vector3d(-512, -512, 0));
  EXPECT_THROW(option("count")->Parse("4x"), OptionError);
  EXPECT_THROW(option("count")->Parse("99999999999"), OptionError);
  EXPECT_THROW(option("share")->Parse("nan"), OptionError);
  EXPECT_THROW(option("origin")->Parse("1,2"), OptionError);
}

TEST(Options, SeedsTakeEvery64BitValue) {
  std::uint64_t seed = 1;
  int count = 0;
  OptionSet set;
  set.Int("seed", &seed, "a seed");
  set.Int("count", &count, "a count");
  set.options()[0].Parse("18446744073709551615");
  EXPECT_EQ(seed, 18446744073709551615ull);
  EXPECT_EQ(set.Find("seed")->get(), nlohmann::json(18446744073709551615ull));
  EXPECT_THROW(set.options()[0].Parse("18446744073709551616"), OptionError);
  EXPECT_THROW(set.options()[0].Parse("-1"), OptionError);
  EXPECT_THROW(set.options()[1].Parse("18446744073709551615"), OptionError);
  set.options()[1].Parse("-7");
  EXPECT_EQ(count, -7);
}

TEST(Options, NegatedFlagsAndTextsKeptInOtherFields) {
  bool write = true;
  int x = 1, y = 2;
  OptionSet set;
  set.NegatedFlag("no_write", &write, "do not write");
  set.Text(
      "pair", [&] { return std::to_string(x) + ":" + std::to_string(y); },
      [&](const std::string& text) {
        if (std::sscanf(text.c_str(), "%d:%d", &x, &y) != 2) ThrowOptionError("pair", "{} is not x:y", text);
      },
      "two numbers");
  EXPECT_EQ(set.ToJson(), nlohmann::json({{"no_write", false}, {"pair", "1:2"}}));
  set.FromJson({{"no_write", true}, {"pair", "5:6"}}, "test");
  EXPECT_FALSE(write);
  EXPECT_EQ(x, 5);
  EXPECT_EQ(y, 6);
  EXPECT_THROW(set.FromJson({{"pair", "5-6"}}, "test"), OptionError);
}

TEST(Options, DeclaringANameTwiceIsABug) {
  int a = 0, b = 0;
  OptionSet set;
  set.Int("n", &a, "one");
  EXPECT_THROW(set.Int("n", &b, "two"), InternalError);
}

// Every `run` option is declared once, with a default inside its own range, and the
// resolved JSON of the defaults reads back to the defaults.
TEST(Options, RunDeclaresEachOptionOnceWithValidDefaults) {
  pipeline::RunOptions run;
  const OptionSet set = OptionSet::Declared(&run);
  EXPECT_GE(set.options().size(), 40u);
  EXPECT_NO_THROW(set.CheckRanges());
  for (const char* name : {"images", "rig", "timestamps", "background", "silhouettes", "sfs_top_cell", "voxel_test",
                           "memory_gb", "seed_mm", "coarse_rule", "panicle_threshold", "out"}) {
    EXPECT_NE(set.Find(name), nullptr) << name;
  }
  pipeline::RunOptions back;
  OptionSet back_set = OptionSet::Declared(&back);
  back_set.FromJson(set.ToJson(), "defaults");
  EXPECT_EQ(OptionsToJson(back), OptionsToJson(run));
}

TEST(Options, CrossOptionRulesNameTheOptionsInvolved) {
  pipeline::RunOptions run;
  run.reconstruct.images_dir = "i";
  run.reconstruct.rig_path = "r";
  run.reconstruct.views.views_evenly = 4;
  run.out_dir = "o";
  try {
    run.Check();
    FAIL() << "neither a model nor masks accepted";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.option(), "model");
    EXPECT_NE(e.detail().find("`panicle_masks`"), std::string::npos) << e.detail();
  }
  run.model_path = "m.pt";
  run.reconstruct.sfs.leaf_cell_voxels = 64;
  try {
    run.Check();
    FAIL() << "leaf cell above the top cell accepted";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.option(), "sfs_leaf_cell");
  }
}

}  // namespace
}  // namespace panicle3d
