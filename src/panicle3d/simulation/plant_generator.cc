#include "panicle3d/simulation/plant_generator.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "panicle3d/core/error.h"
#include "panicle3d/simulation/random.h"

namespace panicle3d::simulation {
namespace {

using Eigen::Vector3d;
using Colour = std::array<float, 3>;

const Vector3d kDown(0, 0, -1);

Colour Mix(const Colour& a, const Colour& b, double u, double brightness = 1.0) {
  Colour c;
  for (int k = 0; k < 3; ++k) {
    c[k] = float(std::clamp(((1 - u) * a[k] + u * b[k]) * brightness, 0.0, 1.0));
  }
  // Plant tissue reflects less blue than red and green; keep that so eq. 1 holds.
  c[2] = std::min({c[2], c[0] * 0.95f, c[1] * 0.95f});
  return c;
}

// Palette (linear RGB). Panicles at flowering are green like leaves; at maturity leaves
// yellow like panicles: colour alone cannot separate them.
const Colour kLeafGreen{0.30f, 0.52f, 0.16f};
const Colour kStemGreen{0.42f, 0.60f, 0.22f};
const Colour kYellow{0.80f, 0.70f, 0.28f};
const Colour kStraw{0.78f, 0.66f, 0.38f};
const Colour kGolden{0.86f, 0.62f, 0.24f};
const Colour kPanicleGreen{0.46f, 0.62f, 0.24f};
const Colour kPot{0.10f, 0.10f, 0.19f};
const Colour kSoil{0.09f, 0.075f, 0.07f};
const Colour kTurntable{0.11f, 0.12f, 0.16f};

// Turns `direction` toward gravity by up to `angle` radians (never past straight down).
Vector3d Droop(const Vector3d& direction, double angle) {
  const Vector3d axis = direction.cross(kDown);
  const double sin_to_down = axis.norm();
  if (sin_to_down < 1e-9) return direction;
  const double to_down = std::atan2(sin_to_down, direction.dot(kDown));
  return Eigen::AngleAxisd(std::min(angle, to_down), axis / sin_to_down) * direction;
}

// A unit vector perpendicular to v.
Vector3d Perpendicular(const Vector3d& v) {
  const Vector3d helper = std::abs(v.z()) < 0.9 ? Vector3d::UnitZ() : Vector3d::UnitX();
  return v.cross(helper).normalized();
}

// Direction at polar angle `tilt` from `axis`, turned by `azimuth` about it.
Vector3d Tilted(const Vector3d& axis, double tilt, double azimuth) {
  const Vector3d u = Perpendicular(axis);
  const Vector3d w = axis.cross(u);
  return (std::cos(tilt) * axis + std::sin(tilt) * (std::cos(azimuth) * u + std::sin(azimuth) * w)).normalized();
}

struct Path {
  std::vector<Vector3d> points;
  std::vector<Vector3d> tangents;
};

// A curve grown in `segments` steps from `start` along `direction`, bending toward
// gravity by `droop_total` radians over its length with a little random waviness.
Path GrowPath(Random& random, const Vector3d& start, const Vector3d& direction, double length, int segments,
              double droop_total, double wobble, double min_z) {
  Path path;
  Vector3d p = start, t = direction.normalized();
  path.points.push_back(p);
  path.tangents.push_back(t);
  const double step = length / segments;
  for (int i = 0; i < segments; ++i) {
    // Gravity bends the distal part more: weight grows along the organ.
    const double weight = 2.0 * (i + 0.5) / segments;
    t = Droop(t, droop_total / segments * weight);
    t = Tilted(t, std::abs(random.Normal(0.0, wobble)), random.Uniform(0, 2 * M_PI));
    const Vector3d next = p + step * t;
    if (next.z() < min_z) break;
    p = next;
    path.points.push_back(p);
    path.tangents.push_back(t);
  }
  return path;
}

class PlantBuilder {
 public:
  PlantBuilder(const PlantOptions& options, PlantModel* model)
      : options_(options), model_(model), random_(options.seed) {}

  void Build() {
    const double s = options_.scale;
    const bool mature = options_.stage == GrowthStage::kMature;
    const double soil_z = options_.pot_height_mm;
    const int tillers = random_.UniformInt(options_.min_tillers, options_.max_tillers);
    model_->tillers = tillers;
    const double clump_radius = (12.0 + 0.9 * tillers) * s;
    for (int i = 0; i < tillers; ++i) {
      const double azimuth = 2 * M_PI * (i + random_.Uniform(-0.3, 0.3)) / tillers;
      const double r = clump_radius * std::sqrt(random_.Uniform(0.15, 1.0));
      const Vector3d base(r * std::cos(azimuth), r * std::sin(azimuth), soil_z - 2.0);
      // Outer tillers lean out more, giving rice's vase shape.
      const double lean = (0.03 + 0.30 * (r / clump_radius)) * random_.Uniform(0.6, 1.3);
      const Vector3d up = Tilted(Vector3d::UnitZ(), lean, azimuth + random_.Normal(0, 0.25));
      BuildTiller(base, up, random_.Uniform(430, 620) * s, mature, soil_z);
    }
    AddBackgroundGeometry();
  }

 private:
  std::uint32_t NewObject() { return next_object_++; }

  void Add(Primitive p, SurfaceLabel label, std::uint32_t object, const Colour& rgb) {
    p.label = label;
    p.object_id = object;
    p.panicle = label == SurfaceLabel::kPanicle ? current_panicle_ : 0;
    p.rgb = rgb;
    p.top_rgb = rgb;
    if (label != SurfaceLabel::kBackground) {
      const Bounds b = PrimitiveBounds(p);
      model_->top_z_mm = std::max(model_->top_z_mm, b.max.z());
      for (double x : {b.min.x(), b.max.x()}) {
        for (double y : {b.min.y(), b.max.y()}) {
          model_->max_radius_mm = std::max(model_->max_radius_mm, std::hypot(x, y));
        }
      }
    }
    model_->primitives.push_back(p);
  }

  void AddTube(const Path& path, double radius_start, double radius_end, SurfaceLabel label, std::uint32_t object,
               const Colour& rgb) {
    const std::size_t n = path.points.size();
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double f = (i + 0.5) / double(n - 1);
      Add(MakeCapsule(path.points[i], path.points[i + 1], radius_start + f * (radius_end - radius_start)), label,
          object, rgb);
    }
  }

  void BuildTiller(const Vector3d& base, const Vector3d& up, double height, bool mature, double soil_z) {
    const double s = options_.scale;
    const std::uint32_t stem = NewObject();
    const Colour stem_colour = mature ? Mix(kStemGreen, kStraw, random_.Uniform(0.4, 0.9), random_.Uniform(0.9, 1.1))
                                      : Mix(kStemGreen, kYellow, random_.Uniform(0.0, 0.2), random_.Uniform(0.9, 1.1));
    const Path stem_path = GrowPath(random_, base, up, height, 14, random_.Uniform(0.0, 0.12), 0.01, soil_z);
    AddTube(stem_path, random_.Uniform(2.0, 2.6) * s, random_.Uniform(1.3, 1.6) * s, SurfaceLabel::kPlant, stem,
            stem_colour);

    // Blades leave the stem at nodes, alternating sides (distichous), the flag leaf last.
    const int leaves = random_.UniformInt(3, 5);
    const double side = random_.Uniform(0, 2 * M_PI);
    for (int l = 0; l < leaves; ++l) {
      const bool flag = l == leaves - 1;
      const double at = flag ? random_.Uniform(0.72, 0.82) : random_.Uniform(0.12, 0.68) * (l + 1) / leaves + 0.05;
      const std::size_t node = std::min(stem_path.points.size() - 1, std::size_t(at * (stem_path.points.size() - 1)));
      const double azimuth = side + (l % 2 ? M_PI : 0.0) + random_.Normal(0, 0.35);
      const double angle = flag ? random_.Uniform(0.10, 0.35) : random_.Uniform(0.25, 0.75);
      const Vector3d direction = Tilted(stem_path.tangents[node], angle, azimuth);
      const double length = (flag ? random_.Uniform(170, 280) : random_.Uniform(260, 430)) * s;
      const double width = (flag ? random_.Uniform(9, 13) : random_.Uniform(7, 11)) * s;
      const double droop = flag ? random_.Uniform(0.1, 0.6) : random_.Uniform(0.6, 2.2);
      // Lower leaves senesce first; at maturity most blades are yellowing.
      double senescence = mature ? random_.Uniform(0.3, 0.85) : random_.Uniform(0.0, 0.2);
      if (!flag && l == 0 && random_.Bernoulli(0.4)) senescence = std::min(0.95, senescence + 0.4);
      BuildLeaf(stem_path.points[node], direction, length, width, droop, senescence, soil_z);
    }

    if (random_.Bernoulli(0.92)) {
      BuildPanicle(stem_path.points.back(), stem_path.tangents.back(), mature, soil_z);
    }
  }

  void BuildLeaf(const Vector3d& start, const Vector3d& direction, double length, double width, double droop,
                 double senescence, double soil_z) {
    const std::uint32_t object = NewObject();
    ++model_->leaves;
    const int segments = 26;
    const Path path = GrowPath(random_, start, direction, length, segments, droop, 0.02, soil_z + 15.0);
    // The blade's width axis starts horizontal, across the leaf, and twists slowly.
    Vector3d across = direction.cross(Vector3d::UnitZ());
    if (across.norm() < 1e-6) across = Vector3d::UnitX();
    across.normalize();
    const double twist_rate = random_.Normal(0.0, 0.5) / segments;
    const double brightness = random_.Uniform(0.85, 1.12);
    std::vector<Vector3d> left, right;
    for (std::size_t i = 0; i < path.points.size(); ++i) {
      const double f = double(i) / segments;
      // Widest at about a third of the length, narrowing to a pointed tip.
      const double shape = f < 0.3 ? 0.55 + 0.45 * f / 0.3 : std::max(0.0, 1.0 - std::pow((f - 0.3) / 0.7, 1.6));
      const Vector3d t = path.tangents[i];
      Vector3d a = (across - across.dot(t) * t);
      if (a.norm() < 1e-6) a = Perpendicular(t);
      a = Eigen::AngleAxisd(twist_rate * i, t) * a.normalized();
      across = a;
      left.push_back(path.points[i] - 0.5 * width * shape * a);
      right.push_back(path.points[i] + 0.5 * width * shape * a);
    }
    for (std::size_t i = 0; i + 1 < left.size(); ++i) {
      const double f = (i + 0.5) / segments;
      const Colour colour = Mix(kLeafGreen, kYellow, std::min(1.0, senescence + 0.25 * f * f), brightness);
      Primitive prism;
      if (MakePrism(left[i], right[i], right[i + 1], options_.leaf_thickness_mm, &prism)) {
        Add(prism, SurfaceLabel::kPlant, object, colour);
      }
      if (MakePrism(left[i], right[i + 1], left[i + 1], options_.leaf_thickness_mm, &prism)) {
        Add(prism, SurfaceLabel::kPlant, object, colour);
      }
    }
  }

  void BuildPanicle(const Vector3d& neck, const Vector3d& direction, bool mature, double soil_z) {
    const double s = options_.scale;
    ++model_->panicles;
    current_panicle_ = std::uint16_t(model_->panicles);
    const int grains_before = model_->grains;
    const std::uint32_t rachis_object = NewObject();
    const double length = random_.Uniform(150, 240) * s;
    // Filling grains weigh the panicle down: upright at flowering, hanging when ripe.
    const double droop = mature ? random_.Uniform(1.2, 2.2) : random_.Uniform(0.3, 0.9);
    const Path rachis = GrowPath(random_, neck, direction, length, 16, droop, 0.015, soil_z + 20.0);
    const double hue = mature ? random_.Uniform(0.0, 1.0) : random_.Uniform(0.1, 0.5);
    const Colour grain_colour = mature ? Mix(kYellow, kGolden, hue, random_.Uniform(0.9, 1.1))
                                       : Mix(kPanicleGreen, kYellow, hue, random_.Uniform(0.9, 1.1));
    const Colour branch_colour = mature ? Mix(kStraw, kGolden, 0.3 * hue) : Mix(kPanicleGreen, kStemGreen, 0.5);
    AddTube(rachis, 1.1 * s, options_.branch_radius_mm, SurfaceLabel::kPanicle, rachis_object, branch_colour);

    const int primaries = random_.UniformInt(8, 14);
    const double golden_angle = M_PI * (3.0 - std::sqrt(5.0));
    const double phase = random_.Uniform(0, 2 * M_PI);
    for (int b = 0; b < primaries; ++b) {
      // Branches crowd toward the base; basal branches are the longest.
      const double f = 0.05 + 0.9 * std::pow(double(b) / primaries, 1.3);
      const std::size_t node = std::min(rachis.points.size() - 1, std::size_t(f * (rachis.points.size() - 1)));
      const Vector3d out = Tilted(rachis.tangents[node], random_.Uniform(0.35, 0.75), phase + b * golden_angle);
      const double branch_length = (1.0 - 0.6 * f) * random_.Uniform(70, 120) * s;
      const Path branch = GrowPath(random_, rachis.points[node], out, branch_length, 8,
                                   droop * random_.Uniform(0.5, 1.0), 0.03, soil_z + 20.0);
      const std::uint32_t branch_object = NewObject();
      AddTube(branch, options_.branch_radius_mm, options_.branch_radius_mm, SurfaceLabel::kPanicle, branch_object,
              branch_colour);
      AddGrains(branch, 0.35, grain_colour);
      // Secondary branches on the lower part of the longer primaries.
      const int secondaries = branch_length > 60 * s ? random_.UniformInt(1, 4) : random_.UniformInt(0, 1);
      for (int k = 0; k < secondaries; ++k) {
        const std::size_t at = std::min(branch.points.size() - 1, std::size_t(1 + k * 1.5));
        const Vector3d sec_out = Tilted(branch.tangents[at], random_.Uniform(0.4, 0.8), random_.Uniform(0, 2 * M_PI));
        const Path secondary = GrowPath(random_, branch.points[at], sec_out, random_.Uniform(18, 40) * s, 4,
                                        droop * 0.5, 0.03, soil_z + 20.0);
        AddTube(secondary, options_.branch_radius_mm, options_.branch_radius_mm, SurfaceLabel::kPanicle, branch_object,
                branch_colour);
        AddGrains(secondary, 0.2, grain_colour);
      }
    }
    model_->panicle_records.push_back({current_panicle_, rachis.points, primaries, model_->grains - grains_before});
    current_panicle_ = 0;
  }

  // Grains along the distal part of a branch (from `start_fraction` of its length),
  // alternating sides, each tilted away from the branch.
  void AddGrains(const Path& branch, double start_fraction, const Colour& colour) {
    const double s = options_.scale;
    double arc = 0;
    std::vector<double> cumulative{0.0};
    for (std::size_t i = 1; i < branch.points.size(); ++i) {
      arc += (branch.points[i] - branch.points[i - 1]).norm();
      cumulative.push_back(arc);
    }
    if (arc <= 0) return;
    const double spacing = random_.Uniform(6.0, 8.0) * s;
    int side = 0;
    for (double d = start_fraction * arc; d <= arc; d += spacing, ++side) {
      std::size_t i = 1;
      while (i + 1 < cumulative.size() && cumulative[i] < d) ++i;
      const double u = (d - cumulative[i - 1]) / std::max(1e-9, cumulative[i] - cumulative[i - 1]);
      const Vector3d p = branch.points[i - 1] + u * (branch.points[i] - branch.points[i - 1]);
      const Vector3d t = branch.tangents[i];
      const Vector3d across = Eigen::AngleAxisd(side * 2.4, t) * Perpendicular(t);
      const Vector3d axis = Tilted(t, random_.Uniform(0.2, 0.5), 0.0);
      const Vector3d long_axis = (axis + 0.4 * across).normalized();
      const Vector3d radii(random_.Uniform(3.3, 3.9) * s, random_.Uniform(1.55, 1.85) * s,
                           random_.Uniform(1.1, 1.3) * s);
      const Vector3d centre = p + (options_.branch_radius_mm + radii.y() * 0.8) * across + 0.6 * radii.x() * long_axis;
      Eigen::Matrix3d axes;
      const Vector3d second = long_axis.cross(across).normalized();
      axes.row(0) = long_axis.transpose();
      axes.row(1) = second.cross(long_axis).normalized().transpose();
      axes.row(2) = second.transpose();
      const Colour grain = Mix(colour, colour, 0.0, random_.Uniform(0.9, 1.1));
      Add(MakeEllipsoid(centre, axes, radii), SurfaceLabel::kPanicle, NewObject(), grain);
      ++model_->grains;
    }
  }

  void AddBackgroundGeometry() {
    Primitive pot = MakeCylinder(options_.pot_radius_mm, 0.0, options_.pot_height_mm);
    Add(pot, SurfaceLabel::kBackground, NewObject(), kPot);
    model_->primitives.back().top_rgb = kSoil;
    Add(MakeCylinder(options_.turntable_radius_mm, -30.0, 0.0), SurfaceLabel::kBackground, NewObject(), kTurntable);
  }

  const PlantOptions& options_;
  PlantModel* model_;
  Random random_;
  std::uint32_t next_object_ = 1;
  std::uint16_t current_panicle_ = 0;  // the panicle being built, whose organs Add() marks
};

}  // namespace

double PanicleRecord::LengthMm() const {
  double length = 0;
  for (std::size_t i = 1; i < rachis.size(); ++i) length += (rachis[i] - rachis[i - 1]).norm();
  return length;
}

PlantModel GeneratePlant(const PlantOptions& options) {
  options.Check();
  PlantModel model;
  PlantBuilder(options, &model).Build();
  return model;
}

}  // namespace panicle3d::simulation
