#pragma once
// The CLI face of the library's declared options (core/options.h): one flag per option,
// named after it ("seed_mm" -> --seed-mm), its help, default and range from the
// declaration. A command with `--options FILE` starts from the options a report.json
// recorded and lets the flags given override them.
#include <deque>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "panicle3d/core/options.h"

namespace panicle3d::cli {

using ::panicle3d::FlagName;  // core/options.h, as the library's reports use them too
using ::panicle3d::WithFlagNames;

class DeclaredFlags {
 public:
  // Adds a flag for every option of `declared` (whose values are shown as the defaults)
  // and, with `replay`, --options FILE.
  DeclaredFlags(CLI::App* command, const OptionSet& declared, bool replay);

  // Sets the options of `target`: first those of the --options file that change the
  // output (where to write, memory and speed settings come from the flags or their
  // defaults), then every flag given. `command` is checked against the file's.
  void Apply(OptionSet& target, const std::string& command) const;

  // Whether the command line gave --options FILE.
  bool Replaying() const { return replay_option_ != nullptr && replay_option_->count() > 0; }

 private:
  struct Given {
    std::string option;
    CLI::Option* flag = nullptr;
    std::vector<std::string> values;  // as typed; several for x,y,z and lists
    bool is_flag = false;
    bool flag_value = false;  // --xyz, or --xyz=false
  };
  std::deque<Given> flags_;  // stable addresses: CLI11 writes into them
  std::filesystem::path options_file_;
  CLI::Option* replay_option_ = nullptr;
};

// Applies the flags (and --options file) to `*options` (DeclaredFlags::Apply).
template <typename T>
void ApplyFlags(const DeclaredFlags& flags, T* options, const std::string& command) {
  OptionSet set = OptionSet::Declared(options);
  flags.Apply(set, command);
}

// The same InputError with options written as flags (an OptionError's subject too).
[[noreturn]] void ThrowWithFlagNames(const InputError& e, const OptionSet& set);

// Runs `body`, rethrowing its InputErrors with options written as flags.
template <typename F>
void WithFlagErrors(const OptionSet& set, F&& body) {
  try {
    body();
  } catch (const InputError& e) {
    ThrowWithFlagNames(e, set);
  }
}

}  // namespace panicle3d::cli
