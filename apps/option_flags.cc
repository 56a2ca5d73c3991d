#include "option_flags.h"

#include <fmt/format.h>

#include "panicle3d/core/error.h"
#include "panicle3d/core/provenance.h"

namespace panicle3d::cli {
namespace {

std::string DefaultText(const Option& o) {
  const nlohmann::json& d = o.default_value;
  if (d.is_string()) return d.get<std::string>().empty() ? "none" : d.get<std::string>();
  if (d.is_array()) {
    std::string text;
    for (const auto& v : d) text += (text.empty() ? "" : ",") + (v.is_string() ? v.get<std::string>() : v.dump());
    return text.empty() ? "none" : text;
  }
  return d.dump();
}

const char* TypeName(const Option& o) {
  switch (o.kind) {
    case OptionKind::kBool: return "";
    case OptionKind::kInt: return "INT";
    case OptionKind::kDouble: return "NUMBER";
    case OptionKind::kText: return "TEXT";
    case OptionKind::kPath:
      return o.path_role == PathRole::kInputFile ? "FILE" : o.path_role == PathRole::kInputFolder ? "DIR" : "PATH";
    case OptionKind::kEnum: return "NAME";
    case OptionKind::kTextList: return "A,B,...";
    case OptionKind::kVector3d:
    case OptionKind::kVector3i: return "X,Y,Z";
  }
  return "";
}

// Other options the help mentions (`name`) are written as flags.
std::string HelpText(const Option& o, const OptionSet& declared) {
  const std::string range = o.RangeText();
  return fmt::format("{} [default {}{}]", WithFlagNames(o.help, declared), DefaultText(o),
                     range.empty() ? "" : "; " + range);
}

}  // namespace

DeclaredFlags::DeclaredFlags(CLI::App* command, const OptionSet& declared, bool replay) {
  for (const Option& o : declared.options()) {
    Given& g = flags_.emplace_back();
    g.option = o.name;
    const std::string flag = FlagName(o.name);
    if (o.kind == OptionKind::kBool) {
      g.is_flag = true;
      g.flag = command->add_flag(flag, g.flag_value, HelpText(o, declared));
    } else if (o.kind == OptionKind::kVector3d || o.kind == OptionKind::kVector3i) {
      g.flag = command->add_option(flag, g.values, HelpText(o, declared))->delimiter(',')->expected(3);
    } else if (o.kind == OptionKind::kTextList) {
      g.flag = command->add_option(flag, g.values, HelpText(o, declared))->delimiter(',');
    } else {
      g.flag = command->add_option(flag, g.values, HelpText(o, declared))->expected(1);
      if (o.kind == OptionKind::kEnum) g.flag->check(CLI::IsMember(o.choices));
    }
    if (!g.is_flag) g.flag->type_name(TypeName(o));
    // The last of a repeated flag counts, as in most command lines; lists accumulate.
    if (o.kind != OptionKind::kTextList && !g.is_flag) g.flag->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  }
  if (replay) {
    replay_option_ = command->add_option(
        "--options", options_file_,
        "report.json of an earlier run (or a JSON object of options): replay its options; flags given override them");
  }
}

void DeclaredFlags::Apply(OptionSet& target, const std::string& command) const {
  WithFlagErrors(target, [&] {
    if (Replaying()) {
      nlohmann::json recorded = ReadOptionsFile(options_file_, command);
      for (const Option& o : target.options()) {
        if (!o.affects_output) recorded.erase(o.name);
      }
      target.FromJson(recorded, options_file_.string());
    }
    for (const Given& g : flags_) {
      if (g.flag->count() == 0) continue;
      Option& o = *std::find_if(target.options().begin(), target.options().end(),
                                [&](const Option& x) { return x.name == g.option; });
      if (g.is_flag) {
        o.set(g.flag_value);
      } else {
        std::string text;
        for (const std::string& v : g.values) text += (text.empty() ? "" : ",") + v;
        o.Parse(text);
      }
    }
  });
}

void ThrowWithFlagNames(const InputError& e, const OptionSet& set) {
  if (const auto* option_error = dynamic_cast<const OptionError*>(&e)) {
    const std::string& name = option_error->option();
    const std::string subject = set.Find(name) != nullptr ? FlagName(name) : name;
    throw InputError(subject + ": " + WithFlagNames(option_error->detail(), set));
  }
  throw InputError(WithFlagNames(e.what(), set));
}

}  // namespace panicle3d::cli
