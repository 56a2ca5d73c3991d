#pragma once
// The order reports list a plant's traits in: the counts and sizes a plant scientist reads
// first, then the means, then anything else report.json holds, by name.
#include <string>
#include <vector>

namespace panicle3d::report {

std::vector<std::string> OrderTraits(std::vector<std::string> keys);

}  // namespace panicle3d::report
