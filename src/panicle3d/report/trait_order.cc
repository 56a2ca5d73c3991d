#include "panicle3d/report/trait_order.h"

#include <algorithm>

namespace panicle3d::report {

std::vector<std::string> OrderTraits(std::vector<std::string> keys) {
  static const std::vector<std::string> first{"panicle_count",
                                              "height_mm",
                                              "panicle_volume_mm3",
                                              "total_panicle_volume_mm3",
                                              "mean_panicle_length_mm",
                                              "sd_panicle_length_mm",
                                              "mean_panicle_volume_mm3",
                                              "mean_primary_branches",
                                              "mean_droop_deg",
                                              "mean_greenness",
                                              "total_panicle_convex_hull_mm3"};
  const auto rank = [](const std::string& key) {
    return std::size_t(std::find(first.begin(), first.end(), key) - first.begin());
  };
  std::stable_sort(keys.begin(), keys.end(), [&](const std::string& a, const std::string& b) {
    return rank(a) != rank(b) ? rank(a) < rank(b) : a < b;
  });
  return keys;
}

}  // namespace panicle3d::report
