#include "panicle3d/core/statistics.h"

#include <algorithm>

#include "panicle3d/core/error.h"

namespace panicle3d {

double Median(std::vector<double> values) {
  if (values.empty()) ThrowInternalError("Median of no values");
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + std::ptrdiff_t(mid)));
}

}  // namespace panicle3d
