#include "panicle3d/report/cloud_payload.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "panicle3d/core/error.h"
#include "panicle3d/report/html.h"

namespace panicle3d::report {
namespace {

void Bounds(const std::vector<ViewerCloud>& clouds, PackedClouds* packed) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const ViewerCloud& c : clouds) {
    for (const Eigen::Vector3f& p : c.cloud->points) {
      lo = lo.cwiseMin(p.cast<double>());
      hi = hi.cwiseMax(p.cast<double>());
    }
  }
  if (!std::isfinite(lo.x())) lo = hi = Eigen::Vector3d::Zero();
  packed->bbox_min_mm = lo;
  packed->bbox_max_mm = hi;
  packed->origin_mm = lo;
  const double span = (hi - lo).maxCoeff();
  packed->step_mm = std::max(span / 65535.0, 1e-3);
}

std::vector<std::uint8_t> Pack(const PointCloud& cloud, const std::vector<std::size_t>& rows, const PackedClouds& frame,
                               const PlyScalarField* panicle) {
  const std::size_t n = rows.size();
  std::vector<std::uint8_t> bytes(6 * n + (panicle ? 2 * n : 0) + (cloud.colors.empty() ? 0 : 3 * n));
  std::uint8_t* out = bytes.data();
  for (const std::size_t row : rows) {
    const Eigen::Vector3d q = (cloud.points[row].cast<double>() - frame.origin_mm) / frame.step_mm;
    for (int axis = 0; axis < 3; ++axis) {
      const auto v = std::uint16_t(std::clamp(std::lround(q[axis]), 0L, 65535L));
      std::memcpy(out, &v, 2);
      out += 2;
    }
  }
  if (panicle != nullptr) {
    for (const std::size_t row : rows) {
      const auto id = std::uint16_t(std::clamp(std::lround(panicle->values[row]), 0L, 65535L));
      std::memcpy(out, &id, 2);
      out += 2;
    }
  }
  if (!cloud.colors.empty()) {
    for (const std::size_t row : rows) {
      std::memcpy(out, cloud.colors[row].data(), 3);
      out += 3;
    }
  }
  return bytes;
}

}  // namespace

std::vector<std::size_t> EvenSample(std::size_t total, std::size_t shown) {
  shown = std::min(shown, total);
  std::vector<std::size_t> rows(shown);
  for (std::size_t j = 0; j < shown; ++j)
    rows[j] = std::size_t(std::uint64_t(j) * total / shown);  // < 2^63 for any cloud a page holds
  return rows;
}

PackedClouds PackClouds(const std::vector<ViewerCloud>& clouds, std::size_t max_points) {
  PackedClouds packed;
  Bounds(clouds, &packed);
  for (const ViewerCloud& c : clouds) packed.total += c.cloud->points.size();
  int order = 0;
  for (const ViewerCloud& c : clouds) {
    const std::size_t total = c.cloud->points.size();
    const std::size_t shown =
        packed.total <= max_points ? total : std::size_t(std::uint64_t(total) * max_points / packed.total);
    const PlyScalarField* panicle = c.cloud->FindScalar("panicle");
    const std::vector<std::uint8_t> bytes = Pack(*c.cloud, EvenSample(total, shown), packed, panicle);
    packed.base64.push_back(Base64(bytes));
    packed.shown += shown;
    packed.specs.push_back({{"name", c.name},
                            {"total", total},
                            {"shown", shown},
                            {"visible", c.visible},
                            {"order", order++},
                            {"colour", c.colour},
                            {"has_colour", !c.cloud->colors.empty()},
                            {"has_panicle", panicle != nullptr},
                            {"colour_by_panicle", c.colour_by_panicle}});
  }
  return packed;
}

}  // namespace panicle3d::report
