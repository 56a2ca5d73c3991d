#pragma once
// Declarative options. Every XxxOptions struct declares each of its options once, in its
// Declare(OptionSet&) member: a name, a help text, the field it lives in and its allowed
// range or names. From that one declaration come the range checks of Check(), the
// options' JSON in both directions (report.json's "options", batch manifests, `--options`)
// and, in the CLI, one flag per option (name "seed_mm" -> "--seed-mm"). The default is
// whatever a default-constructed struct holds, so it too is written only once.
//
// Library errors name options, not flags: OptionError("seed_mm", "...") reads
// "seed_mm: ...", and other options a message mentions are written `name`, so that a
// front end can rename all of them (the CLI shows "--seed-mm: ...").
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "panicle3d/core/error.h"

namespace panicle3d {

class OptionError : public InputError {
 public:
  OptionError(std::string option, std::string detail);
  const std::string& option() const { return option_; }
  const std::string& detail() const { return detail_; }

 private:
  std::string option_, detail_;
};

template <typename... Args>
[[noreturn]] void ThrowOptionError(const std::string& option, fmt::format_string<Args...> format, Args&&... args) {
  throw OptionError(option, fmt::format(format, std::forward<Args>(args)...));
}

enum class OptionKind { kBool, kInt, kDouble, kText, kPath, kEnum, kTextList, kVector3d, kVector3i };

// What a path option is to the command: the inputs are what report.json checksums and
// what no output may replace.
enum class PathRole { kInputFile, kInputFolder, kOutput };

// One declared option, bound to a field of one struct instance.
struct Option {
  std::string name;  // JSON key; the CLI flag is "--" + name with '_' -> '-'
  std::string help;
  OptionKind kind = OptionKind::kText;
  PathRole path_role = PathRole::kInputFile;  // kPath only
  // False for options that cannot change what is computed (where the output goes, how
  // much memory or which bit-identical kernel is used): batch reuse ignores them.
  bool affects_output = true;
  std::vector<std::string> choices;  // kEnum: the names
  // kPath: values that name no file but a source (`timestamps` exif): never checksummed,
  // made absolute or guarded as inputs.
  std::vector<std::string> keywords;
  bool IsKeyword(const std::string& value) const;
  double min = -std::numeric_limits<double>::infinity(), max = std::numeric_limits<double>::infinity();
  bool min_open = false, max_open = false;  // (min, ...] instead of [min, ...]
  nlohmann::json default_value;             // filled by OptionSet::Declared

  std::function<nlohmann::json()> get;
  std::function<void(const nlohmann::json&)> set;  // throws OptionError for a value of the wrong type

  // "[0, 765]", "(0, 1000]", "eq1|hsv|background", "" when unbounded.
  std::string RangeText() const;
  // The problem with the field's current value, or "" (ranges and enum names only).
  std::string Problem() const;
  // Sets the field from command-line text ("0.5", "grid", "a,b,c", "1,2,3").
  void Parse(const std::string& text);
};

// Refines the option just declared.
class OptionBuilder {
 public:
  explicit OptionBuilder(Option* option) : option_(option) {}
  OptionBuilder& Min(double value, bool open = false);
  OptionBuilder& Max(double value, bool open = false);
  OptionBuilder& Range(double low, double high) { return Min(low).Max(high); }
  OptionBuilder& Positive() { return Min(0, true); }
  OptionBuilder& NoEffectOnOutput();
  OptionBuilder& Keyword(const std::string& value);  // see Option::keywords

 private:
  Option* option_;
};

// An enum's names, in the order the help lists them: declared once, for the option and
// for whatever else spells the enum (ToString, files that store it).
template <typename E>
using EnumNames = std::vector<std::pair<E, std::string>>;

// The name of `value` in `names`; InternalError for a value without one.
template <typename E>
const std::string& NameOf(const EnumNames<E>& names, E value) {
  for (const auto& [v, text] : names) {
    if (v == value) return text;
  }
  ThrowInternalError("enum value {} has no name", int(value));
}

class OptionSet {
 public:
  OptionBuilder Flag(const std::string& name, bool* field, const std::string& help);
  // A flag that is true when `field` is false ("no_truth_voxels" of write_truth_voxels).
  OptionBuilder NegatedFlag(const std::string& name, bool* field, const std::string& help);
  OptionBuilder Int(const std::string& name, int* field, const std::string& help);
  OptionBuilder Int(const std::string& name, std::uint64_t* field, const std::string& help);  // seeds
  OptionBuilder Number(const std::string& name, double* field, const std::string& help);
  OptionBuilder Text(const std::string& name, std::string* field, const std::string& help);
  // A text option whose value lives in other fields (a chessboard "14x9" in two counts):
  // `get` spells it, `set` parses a text into the fields, throwing OptionError naming
  // the option for one it cannot read.
  OptionBuilder Text(const std::string& name, std::function<std::string()> get,
                     std::function<void(const std::string&)> set, const std::string& help);
  OptionBuilder Path(const std::string& name, std::filesystem::path* field, PathRole role, const std::string& help);
  OptionBuilder TextList(const std::string& name, std::vector<std::string>* field, const std::string& help);
  OptionBuilder Vector(const std::string& name, Eigen::Vector3d* field, const std::string& help);
  OptionBuilder Vector(const std::string& name, Eigen::Vector3i* field, const std::string& help);
  // An enum with its names, in the order the help lists them.
  template <typename E>
  OptionBuilder Enum(const std::string& name, E* field, EnumNames<E> names, const std::string& help);

  const std::vector<Option>& options() const { return options_; }
  std::vector<Option>& options() { return options_; }
  const Option* Find(const std::string& name) const;

  // Every option's range, throwing OptionError for the first one out of range.
  void CheckRanges() const;
  // {name: value} of every option (defaults included).
  nlohmann::json ToJson() const;
  // Sets the options a JSON object names; an unknown name is an OptionError naming
  // `source` (e.g. the file it came from).
  void FromJson(const nlohmann::json& object, const std::string& source);

  // The options of `target`, bound to it, each with the default of a default-constructed T.
  template <typename T>
  static OptionSet Declared(T* target);

 private:
  Option& Add(const std::string& name, OptionKind kind, const std::string& help);
  template <typename V>
  OptionBuilder AddVector(const std::string& name, V* field, OptionKind kind, const std::string& help);
  std::vector<Option> options_;
};

template <typename E>
OptionBuilder OptionSet::Enum(const std::string& name, E* field, EnumNames<E> names, const std::string& help) {
  Option& o = Add(name, OptionKind::kEnum, help);
  for (const auto& entry : names) o.choices.push_back(entry.second);
  o.get = [field, names, name]() -> nlohmann::json {
    for (const auto& [value, text] : names) {
      if (value == *field) return text;
    }
    ThrowOptionError(name, "{} is not one of its named values", int(*field));
  };
  o.set = [field, names, name](const nlohmann::json& j) {
    if (j.is_string()) {
      for (const auto& [value, text] : names) {
        if (text == j.get<std::string>()) {
          *field = value;
          return;
        }
      }
    }
    std::string list;
    for (const auto& entry : names) list += (list.empty() ? "" : ", ") + entry.second;
    ThrowOptionError(name, "{} is not one of {}", j.is_string() ? j.get<std::string>() : j.dump(), list);
  };
  return OptionBuilder(&o);
}

template <typename T>
OptionSet OptionSet::Declared(T* target) {
  T defaults{};
  OptionSet default_set;
  defaults.Declare(default_set);
  OptionSet set;
  target->Declare(set);
  for (std::size_t i = 0; i < set.options_.size(); ++i) set.options_[i].default_value = default_set.options_[i].get();
  return set;
}

// The command-line flag of an option: "seed_mm" -> "--seed-mm".
std::string FlagName(const std::string& option);

// `message` with every `name` in backquotes that `is_option` accepts written as its flag:
// how library errors and warnings that name options read to someone typing commands (the
// CLI's messages, the warnings a report page shows).
std::string WithFlagNames(const std::string& message, const std::function<bool(const std::string&)>& is_option);
// The same for the options of `set`.
std::string WithFlagNames(const std::string& message, const OptionSet& set);

// The range checks of every option of `options`, for its Check().
template <typename T>
void CheckDeclaredRanges(const T& options) {
  T copy = options;
  OptionSet::Declared(&copy).CheckRanges();
}

// Resolved options as JSON: every option with its value, defaults included.
template <typename T>
nlohmann::json OptionsToJson(const T& options) {
  T copy = options;
  return OptionSet::Declared(&copy).ToJson();
}

}  // namespace panicle3d
