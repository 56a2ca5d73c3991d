#include "panicle3d/traits/panicle_table.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "panicle3d/core/atomic_file.h"
#include "panicle3d/core/error.h"

namespace panicle3d::traits {
namespace {

std::string Number(double value, int decimals) {
  return std::isnan(value) ? std::string() : fmt::format("{:.{}f}", value, decimals);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields(1);
  for (const char c : line) {
    if (c == ',') {
      fields.emplace_back();
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  return fields;
}

double ParseField(const std::string& text, const std::filesystem::path& path, std::size_t line,
                  const std::string& column) {
  if (text.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size()) {
    ThrowInputError("{}:{}: column {} holds '{}', not a number; see docs/formats.md#panicles-csv", path.string(), line,
                    column, text);
  }
  return value;
}

// The record of one row, by column position.
PanicleTraits RowTraits(const std::vector<double>& v) {
  PanicleTraits t;
  t.panicle = std::uint32_t(v[0]);
  t.voxels = std::uint64_t(v[1]);
  t.volume_mm3 = v[2];
  t.length_mm = v[3];
  t.base_mm = {v[4], v[5], v[6]};
  t.tip_mm = {v[7], v[8], v[9]};
  t.primary_branches = int(v[10]);
  t.convex_hull_mm3 = v[11];
  t.droop_deg = v[12];
  t.rgb = {v[13], v[14], v[15]};
  t.greenness = v[16];
  return t;
}

}  // namespace

const std::vector<std::string>& PanicleColumns() {
  static const std::vector<std::string> kColumns{
      "panicle",   "voxels",   "volume_mm3", "length_mm", "base_x_mm",        "base_y_mm",
      "base_z_mm", "tip_x_mm", "tip_y_mm",   "tip_z_mm",  "primary_branches", "convex_hull_mm3",
      "droop_deg", "red",      "green",      "blue",      "greenness"};
  return kColumns;
}

std::string PanicleHeader(bool with_plant) {
  std::string header = with_plant ? "plant" : "";
  for (const std::string& column : PanicleColumns()) header += (header.empty() ? "" : ",") + column;
  return header + "\n";
}

std::string PanicleRows(const std::vector<PanicleTraits>& panicles, const std::string& plant) {
  std::string text;
  for (const PanicleTraits& t : panicles) {
    if (!plant.empty()) text += plant + ",";
    text +=
        fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", t.panicle, t.voxels,
                    Number(t.volume_mm3, 1), Number(t.length_mm, 2), Number(t.base_mm.x(), 2), Number(t.base_mm.y(), 2),
                    Number(t.base_mm.z(), 2), Number(t.tip_mm.x(), 2), Number(t.tip_mm.y(), 2), Number(t.tip_mm.z(), 2),
                    t.primary_branches, Number(t.convex_hull_mm3, 1), Number(t.droop_deg, 2), Number(t.rgb.x(), 1),
                    Number(t.rgb.y(), 1), Number(t.rgb.z(), 1), Number(t.greenness, 4));
  }
  return text;
}

void WritePanicleTable(const std::filesystem::path& path, const std::vector<PanicleTraits>& panicles) {
  WriteBytesAtomically(path, PanicleHeader(false) + PanicleRows(panicles));
}

std::vector<PanicleTraits> ReadPanicleTable(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) {
    ThrowInputError("{}: cannot read the panicle table; give a folder that `panicle3d run` wrote (it writes "
                    "panicles.csv)",
                    path.string());
  }
  std::string line;
  std::getline(in, line);
  if (SplitCsv(line) != PanicleColumns()) {
    ThrowInputError("{}: the header is not that of a panicle table ({}...); see docs/formats.md#panicles-csv",
                    path.string(), PanicleColumns().front());
  }
  std::vector<PanicleTraits> panicles;
  for (std::size_t number = 2; std::getline(in, line); ++number) {
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> fields = SplitCsv(line);
    if (fields.size() != PanicleColumns().size()) {
      ThrowInputError("{}:{}: {} fields where the header has {}; see docs/formats.md#panicles-csv", path.string(),
                      number, fields.size(), PanicleColumns().size());
    }
    std::vector<double> values;
    for (std::size_t c = 0; c < fields.size(); ++c)
      values.push_back(ParseField(fields[c], path, number, PanicleColumns()[c]));
    // panicle, voxels and primary_branches are counts.
    for (const std::size_t c : {std::size_t(0), std::size_t(1), std::size_t(10)}) {
      const double low = c == 0 ? 1 : 0, high = c == 0 ? 4294967295.0 : 9007199254740992.0;
      if (!(values[c] >= low && values[c] <= high) || values[c] != std::floor(values[c])) {
        ThrowInputError("{}:{}: {} '{}' is not {} integer; see docs/formats.md#panicles-csv", path.string(), number,
                        PanicleColumns()[c], fields[c], c == 0 ? "a positive" : "a non-negative");
      }
    }
    panicles.push_back(RowTraits(values));
  }
  return panicles;
}

nlohmann::json SummaryJson(const PlantPanicleSummary& s) {
  auto number = [](double v) { return std::isnan(v) ? nlohmann::json() : nlohmann::json(v); };
  return {{"panicle_count", s.panicle_count},
          {"mean_panicle_length_mm", number(s.mean_length_mm)},
          {"sd_panicle_length_mm", number(s.sd_length_mm)},
          {"total_panicle_volume_mm3", s.total_volume_mm3},
          {"mean_panicle_volume_mm3", number(s.mean_volume_mm3)},
          {"total_panicle_convex_hull_mm3", s.total_convex_hull_mm3},
          {"mean_primary_branches", number(s.mean_primary_branches)},
          {"mean_droop_deg", number(s.mean_droop_deg)},
          {"mean_greenness", number(s.mean_greenness)}};
}

}  // namespace panicle3d::traits
