#pragma once
// OUT/panicles.csv (docs/formats.md#panicles-csv): a header row, then one row per panicle
// with its traits (panicle_traits.h); a plant without panicles has the header alone. The
// population table of `batch` adds a leading `plant` column.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "panicle3d/traits/panicle_traits.h"

namespace panicle3d::traits {

// The columns after `plant`, in order.
const std::vector<std::string>& PanicleColumns();

// One CSV line per panicle (no header), each prefixed by "plant," when plant is not empty.
std::string PanicleRows(const std::vector<PanicleTraits>& panicles, const std::string& plant = {});
std::string PanicleHeader(bool with_plant);

void WritePanicleTable(const std::filesystem::path& path, const std::vector<PanicleTraits>& panicles);

// Reads a table written by WritePanicleTable (rachis_mm stays empty, NaN where a field is
// empty). Throws InputError naming the file when it is missing or malformed.
std::vector<PanicleTraits> ReadPanicleTable(const std::filesystem::path& path);

// report.json `traits` entries for the panicles.
nlohmann::json SummaryJson(const PlantPanicleSummary& summary);

}  // namespace panicle3d::traits
