#include "panicle3d/core/options.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <regex>
#include <type_traits>

namespace panicle3d {
namespace {

std::vector<std::string> SplitCommas(const std::string& text) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    parts.push_back(text.substr(start, comma - start));
    if (comma == std::string::npos) return parts;
    start = comma + 1;
  }
}

double ParseDouble(const std::string& option, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(value)) {
    ThrowOptionError(option, "{} is not a number", text);
  }
  return value;
}

// A signed whole number, or an unsigned one above the signed range (64-bit seeds).
nlohmann::json ParseInteger(const std::string& option, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  if (!text.empty() && end == text.c_str() + text.size() && errno != ERANGE) return value;
  if (!text.empty() && text[0] != '-' && errno == ERANGE) {
    errno = 0;
    const unsigned long long big = std::strtoull(text.c_str(), &end, 10);
    if (end == text.c_str() + text.size() && errno != ERANGE) return big;
  }
  ThrowOptionError(option, "{} is not a whole number", text);
}

int ToInt(const std::string& option, const nlohmann::json& j) {
  if (j.is_number_unsigned() && j.get<std::uint64_t>() <= std::uint64_t(std::numeric_limits<int>::max())) {
    return j.get<int>();
  }
  if (j.is_number_integer() && !j.is_number_unsigned() && j.get<long long>() >= std::numeric_limits<int>::min() &&
      j.get<long long>() <= std::numeric_limits<int>::max()) {
    return j.get<int>();
  }
  ThrowOptionError(option, "{} is not a whole number", j.dump());
}

std::uint64_t ToUnsigned(const std::string& option, const nlohmann::json& j) {
  if (j.is_number_unsigned()) return j.get<std::uint64_t>();
  if (j.is_number_integer() && j.get<long long>() >= 0) return std::uint64_t(j.get<long long>());
  ThrowOptionError(option, "{} is not a whole number of 0 or more", j.dump());
}

double ToDouble(const std::string& option, const nlohmann::json& j) {
  if (j.is_number()) return j.get<double>();
  ThrowOptionError(option, "{} is not a number", j.dump());
}

std::string ToText(const std::string& option, const nlohmann::json& j) {
  if (j.is_string()) return j.get<std::string>();
  ThrowOptionError(option, "{} is not a text", j.dump());
}

std::string FormatNumber(double value) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return fmt::format("{}", value);
}

}  // namespace

OptionError::OptionError(std::string option, std::string detail)
    : InputError(option + ": " + detail), option_(std::move(option)), detail_(std::move(detail)) {}

std::string Option::RangeText() const {
  if (kind == OptionKind::kEnum) {
    std::string list;
    for (const std::string& c : choices) list += (list.empty() ? "" : "|") + c;
    return list;
  }
  if (std::isinf(min) && std::isinf(max)) return "";
  return fmt::format("{}{}, {}{}", min_open || std::isinf(min) ? "(" : "[", FormatNumber(min), FormatNumber(max),
                     max_open || std::isinf(max) ? ")" : "]");
}

std::string Option::Problem() const {
  std::vector<double> values;
  const nlohmann::json value = get();
  if (kind == OptionKind::kInt || kind == OptionKind::kDouble) values.push_back(value.get<double>());
  if (kind == OptionKind::kVector3d || kind == OptionKind::kVector3i) {
    for (const auto& v : value) values.push_back(v.get<double>());
  }
  for (const double v : values) {
    const bool low = min_open ? !(v > min) : !(v >= min);
    const bool high = max_open ? !(v < max) : !(v <= max);
    if (low || high || !std::isfinite(v)) {
      return fmt::format("{} is out of range; give a value in {}", value.dump(), RangeText());
    }
  }
  return "";
}

void Option::Parse(const std::string& text) {
  switch (kind) {
    case OptionKind::kBool:
      if (text != "true" && text != "false" && text != "1" && text != "0") {
        ThrowOptionError(name, "{} is not true or false", text);
      }
      set(text == "true" || text == "1");
      return;
    case OptionKind::kInt: set(ParseInteger(name, text)); return;
    case OptionKind::kDouble: set(ParseDouble(name, text)); return;
    case OptionKind::kText:
    case OptionKind::kPath:
    case OptionKind::kEnum: set(text); return;
    case OptionKind::kTextList: set(text.empty() ? std::vector<std::string>{} : SplitCommas(text)); return;
    case OptionKind::kVector3d:
    case OptionKind::kVector3i: {
      const std::vector<std::string> parts = SplitCommas(text);
      if (parts.size() != 3) ThrowOptionError(name, "{}: give three comma-separated values x,y,z", text);
      nlohmann::json array = nlohmann::json::array();
      for (const std::string& p : parts) {
        if (kind == OptionKind::kVector3i) {
          array.push_back(ParseInteger(name, p));
        } else {
          array.push_back(ParseDouble(name, p));
        }
      }
      set(array);
      return;
    }
  }
}

OptionBuilder& OptionBuilder::Min(double value, bool open) {
  option_->min = value;
  option_->min_open = open;
  return *this;
}

OptionBuilder& OptionBuilder::Max(double value, bool open) {
  option_->max = value;
  option_->max_open = open;
  return *this;
}

OptionBuilder& OptionBuilder::NoEffectOnOutput() {
  option_->affects_output = false;
  return *this;
}

OptionBuilder& OptionBuilder::Keyword(const std::string& value) {
  option_->keywords.push_back(value);
  return *this;
}

bool Option::IsKeyword(const std::string& value) const {
  return std::find(keywords.begin(), keywords.end(), value) != keywords.end();
}

Option& OptionSet::Add(const std::string& name, OptionKind kind, const std::string& help) {
  if (Find(name) != nullptr) ThrowInternalError("option {} is declared twice", name);
  Option& o = options_.emplace_back();
  o.name = name;
  o.kind = kind;
  o.help = help;
  return o;
}

OptionBuilder OptionSet::Flag(const std::string& name, bool* field, const std::string& help) {
  Option& o = Add(name, OptionKind::kBool, help);
  o.get = [field] { return nlohmann::json(*field); };
  o.set = [field, name](const nlohmann::json& j) {
    if (!j.is_boolean()) ThrowOptionError(name, "{} is not true or false", j.dump());
    *field = j.get<bool>();
  };
  return OptionBuilder(&o);
}

OptionBuilder OptionSet::NegatedFlag(const std::string& name, bool* field, const std::string& help) {
  Option& o = Add(name, OptionKind::kBool, help);
  o.get = [field] { return nlohmann::json(!*field); };
  o.set = [field, name](const nlohmann::json& j) {
    if (!j.is_boolean()) ThrowOptionError(name, "{} is not true or false", j.dump());
    *field = !j.get<bool>();
  };
  return OptionBuilder(&o);
}

OptionBuilder OptionSet::Int(const std::string& name, int* field, const std::string& help) {
  Option& o = Add(name, OptionKind::kInt, help);
  o.get = [field] { return nlohmann::json(*field); };
  o.set = [field, name](const nlohmann::json& j) { *field = ToInt(name, j); };
  return OptionBuilder(&o);
}

OptionBuilder OptionSet::Int(const std::string& name, std::uint64_t* field, const std::string& help) {
  Option& o = Add(name, OptionKind::kInt, help);
  o.get = [field] { return nlohmann::json(*field); };
  o.set = [field, name](const nlohmann::json& j) { *field = ToUnsigned(name, j); };
  return OptionBuilder(&o);
}

OptionBuilder OptionSet::Number(const std::string& name, double* field, const std::string& help) {
  Option& o = Add(name, OptionKind::kDouble, help);
  o.get = [field] { return nlohmann::json(*field); };
  o.set = [field, name](const nlohmann::json& j) { *field = ToDouble(name, j); };
  return OptionBuilder(&o);
}

OptionBuilder OptionSet::Text(const std::string& name, std::string* field, const std::string& help) {
  Option& o = Add(name, OptionKind::kText, help);
  o.get = [field] { return nlohmann::json(*field); };
  o.set = [field, name](const nlohmann::json& j) { *field = ToText(name, j); };
  return OptionBuilder(&o);
}

OptionBuilder OptionSet::Text(const std::string& name, std::function<std::string()> get,
                              std::function<void(const std::string&)> set, const std::string& help) {
  Option& o = Add(name, OptionKind::kText, help);
  o.get = [get] { return nlohmann::json(get()); };
  o.set = [set, name](const nlohmann::json& j) { set(ToText(name, j)); };
  return OptionBuilder(&o);
}

OptionBuilder OptionSet::Path(const std::string& name, std::filesystem::path* field, PathRole role,
                              const std::string& help) {
  Option& o = Add(name, OptionKind::kPath, help);
  o.path_role = role;
  o.get = [field] { return nlohmann::json(field->string()); };
  o.set = [field, name](const nlohmann::json& j) { *field = ToText(name, j); };
  return OptionBuilder(&o);
}

OptionBuilder OptionSet::TextList(const std::string& name, std::vector<std::string>* field, const std::string& help) {
  Option& o = Add(name, OptionKind::kTextList, help);
  o.get = [field] { return nlohmann::json(*field); };
  o.set = [field, name](const nlohmann::json& j) {
    if (!j.is_array()) ThrowOptionError(name, "{} is not a list of texts", j.dump());
    std::vector<std::string> values;
    for (const auto& item : j) values.push_back(ToText(name, item));
    *field = values;
  };
  return OptionBuilder(&o);
}

template <typename V>
OptionBuilder OptionSet::AddVector(const std::string& name, V* field, OptionKind kind, const std::string& help) {
  Option& o = Add(name, kind, help);
  o.get = [field] { return nlohmann::json{(*field)[0], (*field)[1], (*field)[2]}; };
  o.set = [field, name](const nlohmann::json& j) {
    if (!j.is_array() || j.size() != 3) ThrowOptionError(name, "{} is not three values x,y,z", j.dump());
    for (int i = 0; i < 3; ++i) {
      if constexpr (std::is_integral_v<typename V::Scalar>) {
        (*field)[i] = ToInt(name, j[i]);
      } else {
        (*field)[i] = ToDouble(name, j[i]);
      }
    }
  };
  return OptionBuilder(&o);
}

OptionBuilder OptionSet::Vector(const std::string& name, Eigen::Vector3d* field, const std::string& help) {
  return AddVector(name, field, OptionKind::kVector3d, help);
}

OptionBuilder OptionSet::Vector(const std::string& name, Eigen::Vector3i* field, const std::string& help) {
  return AddVector(name, field, OptionKind::kVector3i, help);
}

const Option* OptionSet::Find(const std::string& name) const {
  for (const Option& o : options_) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

void OptionSet::CheckRanges() const {
  for (const Option& o : options_) {
    if (const std::string problem = o.Problem(); !problem.empty()) throw OptionError(o.name, problem);
  }
}

nlohmann::json OptionSet::ToJson() const {
  nlohmann::json j = nlohmann::json::object();
  for (const Option& o : options_) j[o.name] = o.get();
  return j;
}

void OptionSet::FromJson(const nlohmann::json& object, const std::string& source) {
  if (!object.is_object()) ThrowInputError("{}: options must be a JSON object of name: value", source);
  for (const auto& item : object.items()) {
    const std::string name = item.key();
    const auto it = std::find_if(options_.begin(), options_.end(), [&](const Option& o) { return o.name == name; });
    if (it == options_.end()) {
      ThrowInputError("{}: '{}' is not an option of this command; remove it (docs/formats.md#options)", source, name);
    }
    it->set(item.value());
  }
}

std::string FlagName(const std::string& option) {
  std::string flag = "--" + option;
  for (char& c : flag) {
    if (c == '_') c = '-';
  }
  return flag;
}

std::string WithFlagNames(const std::string& message, const OptionSet& set) {
  return WithFlagNames(message, [&set](const std::string& name) { return set.Find(name) != nullptr; });
}

std::string WithFlagNames(const std::string& message, const std::function<bool(const std::string&)>& is_option) {
  static const std::regex quoted("`([a-z0-9_]+)`");
  std::string out;
  auto begin = std::sregex_iterator(message.begin(), message.end(), quoted);
  std::size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    out += message.substr(last, std::size_t(m.position()) - last);
    const std::string name = m[1].str();
    out += is_option(name) ? FlagName(name) : m.str();
    last = std::size_t(m.position() + m.length());
  }
  return out + message.substr(last);
}

}  // namespace panicle3d
