// The declared options of simulate, segment, train, calibrate, evaluate and batch: each
// struct's defaults are inside their own ranges, every option has a name of its own and its
// own field, and the JSON of the options reads back to the same options.
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "panicle3d/batch/batch.h"
#include "panicle3d/batch/slurm.h"
#include "panicle3d/calibration/intrinsics.h"
#include "panicle3d/calibration/overlay.h"
#include "panicle3d/calibration/turntable.h"
#include "panicle3d/core/options.h"
#include "panicle3d/evaluation/metrics2d.h"
#include "panicle3d/evaluation/metrics3d.h"
#include "panicle3d/evaluation/traits_metrics.h"
#include "panicle3d/report/report_options.h"
#include "panicle3d/segmentation2d/colour_threshold.h"
#include "panicle3d/segmentation2d/segment.h"
#include "panicle3d/segmentation2d/train.h"
#include "panicle3d/simulation/simulator.h"
#include "panicle3d/traits/panicle_traits.h"

namespace panicle3d {
namespace {

// A value of the option's kind that differs from `value` and that its setter accepts: a
// text gets a digit appended (so a chessboard "14x9" stays a pattern), an enum its next name.
nlohmann::json Changed(const Option& o, const nlohmann::json& value) {
  switch (o.kind) {
    case OptionKind::kBool: return !value.get<bool>();
    case OptionKind::kInt:
      return value.is_number_unsigned() ? nlohmann::json(value.get<std::uint64_t>() + 1)
                                        : nlohmann::json(value.get<long long>() + 1);
    case OptionKind::kDouble: return value.get<double>() + 0.5;
    case OptionKind::kText:
    case OptionKind::kPath: return value.get<std::string>() + "1";
    case OptionKind::kEnum: {
      const auto at = std::find(o.choices.begin(), o.choices.end(), value.get<std::string>());
      return o.choices[(std::size_t(at - o.choices.begin()) + 1) % o.choices.size()];
    }
    case OptionKind::kTextList: {
      nlohmann::json list = value;
      list.push_back("x");
      return list;
    }
    case OptionKind::kVector3d:
    case OptionKind::kVector3i: {
      nlohmann::json v = nlohmann::json::array();
      for (const auto& x : value) {
        if (o.kind == OptionKind::kVector3d) {
          v.push_back(x.get<double>() + 0.5);
        } else {
          v.push_back(x.get<int>() + 1);
        }
      }
      return v;
    }
  }
  return value;
}

template <typename T>
void ExpectSoundDeclarations(const std::string& what) {
  SCOPED_TRACE(what);
  T defaults{};
  EXPECT_NO_THROW(CheckDeclaredRanges(defaults));
  const OptionSet declared = OptionSet::Declared(&defaults);
  ASSERT_FALSE(declared.options().empty());
  std::set<std::string> names;
  for (const Option& o : declared.options()) {
    EXPECT_TRUE(names.insert(o.name).second) << o.name << " is declared twice";
    EXPECT_EQ(o.default_value, o.get()) << o.name;
    EXPECT_FALSE(o.help.empty()) << o.name;
  }

  // Every option changed at once: each must still read its own value (no two options share
  // a field), and the JSON must restore all of them into a fresh struct.
  T changed{};
  OptionSet set = OptionSet::Declared(&changed);
  nlohmann::json expected = nlohmann::json::object();
  for (Option& o : set.options()) {
    expected[o.name] = Changed(o, o.get());
    ASSERT_NE(expected[o.name], o.default_value) << o.name;
    o.set(expected[o.name]);
  }
  const nlohmann::json j = OptionsToJson(changed);
  EXPECT_EQ(j, expected);
  T back{};
  OptionSet back_set = OptionSet::Declared(&back);
  back_set.FromJson(j, what);
  EXPECT_EQ(OptionsToJson(back), j);
}

TEST(CommandOptions, EachStructDeclaresItsOptionsSoundly) {
  ExpectSoundDeclarations<simulation::SimulateOptions>("SimulateOptions");
  ExpectSoundDeclarations<simulation::PlantOptions>("PlantOptions");
  ExpectSoundDeclarations<simulation::RenderOptions>("RenderOptions");
  ExpectSoundDeclarations<simulation::SimulatedRigOptions>("SimulatedRigOptions");
  ExpectSoundDeclarations<simulation::ChessboardSpec>("ChessboardSpec");
  ExpectSoundDeclarations<segmentation2d::SegmentOptions>("SegmentOptions");
  ExpectSoundDeclarations<segmentation2d::ColourThresholdFitOptions>("ColourThresholdFitOptions");
  ExpectSoundDeclarations<segmentation2d::SegmentCommandOptions>("SegmentCommandOptions");
  ExpectSoundDeclarations<segmentation2d::TrainOptions>("TrainOptions");
  ExpectSoundDeclarations<calibration::ChessboardPattern>("ChessboardPattern");
  ExpectSoundDeclarations<calibration::IntrinsicsOptions>("IntrinsicsOptions");
  ExpectSoundDeclarations<calibration::TurntableOptions>("TurntableOptions");
  ExpectSoundDeclarations<calibration::CheckOptions>("CheckOptions");
  ExpectSoundDeclarations<evaluation::Evaluate2dOptions>("Evaluate2dOptions");
  ExpectSoundDeclarations<evaluation::Evaluate3dOptions>("Evaluate3dOptions");
  ExpectSoundDeclarations<evaluation::EvaluateTraitsOptions>("EvaluateTraitsOptions");
  ExpectSoundDeclarations<traits::PanicleTraitOptions>("PanicleTraitOptions");
  ExpectSoundDeclarations<batch::BatchOptions>("BatchOptions");
  ExpectSoundDeclarations<batch::SlurmOptions>("SlurmOptions");
  ExpectSoundDeclarations<batch::BatchCommandOptions>("BatchCommandOptions");
  ExpectSoundDeclarations<report::ReportOptions>("ReportOptions");
}

template <typename T>
std::set<std::string> NamesOf() {
  T options{};
  std::set<std::string> names;
  const OptionSet set = OptionSet::Declared(&options);
  for (const Option& o : set.options()) names.insert(o.name);
  return names;
}

void ExpectNames(const std::set<std::string>& declared, const std::vector<std::string>& flags,
                 const std::string& command) {
  for (const std::string& flag : flags) EXPECT_EQ(declared.count(flag), 1u) << command << " lost " << flag;
}

// The flags each command had before its options were declared: a user contract.
TEST(CommandOptions, EveryEarlierFlagIsStillAnOption) {
  ExpectNames(NamesOf<simulation::SimulateOptions>(),
              {"out", "seed", "views", "width", "height", "stage", "calibration", "calibration_views", "format",
               "jpeg_quality", "supersampling", "noise_sigma", "min_tillers", "max_tillers", "overwrite",
               "no_truth_voxels", "grid_origin", "grid_dims", "voxel_mm"},
              "simulate");
  ExpectNames(NamesOf<segmentation2d::SegmentCommandOptions>(),
              {"model", "images", "out", "silhouettes", "panicle_threshold", "batch", "reduction", "threads",
               "colour_baseline", "fit_images", "fit_labels", "fit_silhouettes"},
              "segment");
  ExpectNames(NamesOf<segmentation2d::TrainOptions>(),
              {"images", "labels", "silhouettes", "out", "arch", "epochs", "lr", "lr_schedule", "momentum",
               "val_fraction", "batch", "class_weighting", "augment", "background_tiles", "image_width", "seed",
               "resume", "threads"},
              "train");
  ExpectNames(NamesOf<calibration::IntrinsicsOptions>(), {"images", "pattern", "square_mm", "out"},
              "calibrate intrinsics");
  ExpectNames(NamesOf<calibration::TurntableOptions>(),
              {"images", "timestamps", "camera", "pattern", "square_mm", "speed_deg_s", "table_offset_mm", "out"},
              "calibrate turntable");
  ExpectNames(NamesOf<calibration::CheckOptions>(), {"rig", "images", "timestamps", "pattern", "square_mm", "out"},
              "calibrate check");
  ExpectNames(NamesOf<evaluation::Evaluate2dOptions>(), {"pred", "truth", "json"}, "evaluate 2d");
  ExpectNames(NamesOf<evaluation::Evaluate3dOptions>(),
              {"srm", "pred", "truth", "json", "grid_origin", "grid_dims", "voxel_mm"}, "evaluate 3d");
  ExpectNames(NamesOf<batch::BatchCommandOptions>(),
              {"plants", "rig", "model", "panicle_masks_subdir", "out", "jobs", "only_plant", "collect", "slurm",
               "partition", "array_limit", "cpus_per_task", "no_submit"},
              "batch");
}

TEST(CommandOptions, NegatedFlagsAndPatternsReadAsTheirFlagsDo) {
  simulation::SimulateOptions simulate;
  OptionSet set = OptionSet::Declared(&simulate);
  EXPECT_EQ(set.Find("no_truth_voxels")->get(), false);
  set.FromJson({{"no_truth_voxels", true}, {"stage", "mature"}, {"seed", 18446744073709551615ull}}, "test");
  EXPECT_FALSE(simulate.write_truth_voxels);
  EXPECT_EQ(simulate.stage, simulation::GrowthStage::kMature);
  EXPECT_EQ(simulate.seed, 18446744073709551615ull);
  EXPECT_EQ(simulation::ToString(simulate.stage), "mature");
  EXPECT_THROW(set.FromJson({{"seed", -1}}, "test"), OptionError);

  calibration::CheckOptions check;
  OptionSet check_set = OptionSet::Declared(&check);
  EXPECT_EQ(check_set.Find("pattern")->get(), "14x9");
  check_set.FromJson({{"pattern", "9X6"}}, "test");
  EXPECT_EQ(check.pattern.inner_x, 9);
  EXPECT_EQ(check.pattern.inner_y, 6);
  try {
    check_set.FromJson({{"pattern", "9by6"}}, "test");
    FAIL() << "9by6 accepted";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.option(), "pattern");
  }
}

// Library checks name options; the CLI writes them as flags (apps/option_flags.h).
TEST(CommandOptions, ChecksNameTheOptions) {
  auto option_of = [](const auto& options) -> std::string {
    try {
      options.Check();
    } catch (const OptionError& e) {
      return e.option();
    }
    return "";
  };
  simulation::SimulateOptions simulate;
  EXPECT_EQ(option_of(simulate), "out");
  simulate.out_dir = "o";
  simulate.plant.max_tillers = 5;
  EXPECT_EQ(option_of(simulate), "max_tillers");
  simulate.plant.max_tillers = 40;
  simulate.grid.voxel_mm = 0.1;
  EXPECT_EQ(option_of(simulate), "voxel_mm");
  simulate.write_truth_voxels = false;
  EXPECT_EQ(option_of(simulate), "");

  calibration::IntrinsicsOptions intrinsics;
  intrinsics.images_dir = "i";
  EXPECT_EQ(option_of(intrinsics), "square_mm");
  intrinsics.pattern.square_mm = 30;
  EXPECT_EQ(option_of(intrinsics), "");

  segmentation2d::SegmentCommandOptions segment;
  segment.segment.images_dir = "i";
  segment.segment.out_dir = "o";
  EXPECT_EQ(option_of(segment), "model");
  segment.colour_baseline = true;
  EXPECT_EQ(option_of(segment), "fit_images");

  segmentation2d::TrainOptions train;
  train.images_dir = "i";
  train.labels_dir = "l";
  EXPECT_EQ(option_of(train), "out");
  train.out_path = "m.pt";
  train.learning_rate = 10;
  EXPECT_EQ(option_of(train), "lr");

  batch::SlurmOptions slurm;
  slurm.partition = "a b";
  EXPECT_EQ(option_of(slurm), "partition");
}

}  // namespace
}  // namespace panicle3d
