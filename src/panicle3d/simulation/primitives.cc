#include "panicle3d/simulation/primitives.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace panicle3d::simulation {
namespace {

Primitive Blank(PrimitiveType type) {
  Primitive p;
  p.type = type;
  p.label = SurfaceLabel::kPlant;
  p.object_id = 0;
  p.rgb = {0.5f, 0.5f, 0.5f};
  p.top_rgb = p.rgb;
  return p;
}

// Entry of a ray into a ball; used for the capsule's end caps.
bool EnterBall(const Eigen::Vector3d& centre, double radius, const Ray& ray, double* t) {
  const Eigen::Vector3d oc = ray.origin - centre;
  const double b = oc.dot(ray.direction);
  const double c = oc.squaredNorm() - radius * radius;
  const double h = b * b - c;
  if (h < 0) return false;
  *t = -b - std::sqrt(h);
  return true;
}

bool IntersectCapsule(const Primitive& p, const Ray& ray, double t_min, double t_max, Hit* hit) {
  // Entry into the infinite cylinder around the axis, accepted if it lands between the
  // end planes; otherwise the entry is through one of the end balls.
  const Eigen::Vector3d ba = p.p1 - p.p0;
  const Eigen::Vector3d oa = ray.origin - p.p0;
  const double baba = ba.squaredNorm();
  const double bard = ba.dot(ray.direction);
  const double baoa = ba.dot(oa);
  const double rdoa = ray.direction.dot(oa);
  const double oaoa = oa.squaredNorm();
  const double a = baba - bard * bard;
  const double b = baba * rdoa - baoa * bard;
  const double c = baba * oaoa - baoa * baoa - p.radius * p.radius * baba;
  const double h = b * b - a * c;
  if (h < 0) return false;
  double t = -1;
  if (a > 1e-12 * baba) {
    const double t_body = (-b - std::sqrt(h)) / a;
    const double y = baoa + t_body * bard;
    if (y > 0 && y < baba) t = t_body;
  }
  if (t < 0) {
    double t_ball = 0;
    t = 1e300;
    if (EnterBall(p.p0, p.radius, ray, &t_ball) && t_ball > t_min) t = t_ball;
    if (EnterBall(p.p1, p.radius, ray, &t_ball) && t_ball > t_min) t = std::min(t, t_ball);
  }
  if (t <= t_min || t >= t_max) return false;
  const Eigen::Vector3d x = ray.origin + t * ray.direction;
  const double s = std::clamp((x - p.p0).dot(ba) / baba, 0.0, 1.0);
  hit->t = t;
  hit->normal = (x - (p.p0 + s * ba)).normalized();
  return true;
}

bool IntersectEllipsoid(const Primitive& p, const Ray& ray, double t_min, double t_max, Hit* hit) {
  // In the frame where the ellipsoid is the unit ball.
  const Eigen::Vector3d o = (p.axes * (ray.origin - p.p0)).cwiseQuotient(p.radii);
  const Eigen::Vector3d d = (p.axes * ray.direction).cwiseQuotient(p.radii);
  const double a = d.squaredNorm();
  const double b = o.dot(d);
  const double c = o.squaredNorm() - 1.0;
  const double h = b * b - a * c;
  if (h < 0) return false;
  const double t = (-b - std::sqrt(h)) / a;
  if (t <= t_min || t >= t_max) return false;
  const Eigen::Vector3d unit = o + t * d;
  hit->t = t;
  hit->normal = (p.axes.transpose() * unit.cwiseQuotient(p.radii)).normalized();
  return true;
}

bool IntersectPrism(const Primitive& p, const Ray& ray, double t_min, double t_max, Hit* hit) {
  // Convex polyhedron as five half-spaces (Kay-Kajiya slabs generalised).
  double t_enter = -1e300, t_exit = 1e300;
  int enter_plane = -1;
  for (int i = 0; i < 5; ++i) {
    const Eigen::Vector3d n = p.planes[i].head<3>();
    const double distance = n.dot(ray.origin) - p.planes[i].w();
    const double rate = n.dot(ray.direction);
    if (std::abs(rate) < 1e-15) {
      if (distance > 0) return false;
      continue;
    }
    const double t = -distance / rate;
    if (rate < 0) {
      if (t > t_enter) {
        t_enter = t;
        enter_plane = i;
      }
    } else {
      t_exit = std::min(t_exit, t);
    }
    if (t_enter > t_exit) return false;
  }
  if (enter_plane < 0 || t_enter <= t_min || t_enter >= t_max) return false;
  hit->t = t_enter;
  hit->normal = p.planes[enter_plane].head<3>();
  return true;
}

bool IntersectCylinder(const Primitive& p, const Ray& ray, double t_min, double t_max, Hit* hit) {
  const Eigen::Vector2d o = ray.origin.head<2>();
  const Eigen::Vector2d d = ray.direction.head<2>();
  double t_enter = -1e300, t_exit = 1e300;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  bool top = false;
  const double a = d.squaredNorm();
  if (a > 1e-18) {
    const double b = o.dot(d);
    const double c = o.squaredNorm() - p.radius * p.radius;
    const double h = b * b - a * c;
    if (h < 0) return false;
    t_enter = (-b - std::sqrt(h)) / a;
    t_exit = (-b + std::sqrt(h)) / a;
    const Eigen::Vector2d radial = (o + t_enter * d) / p.radius;
    normal = Eigen::Vector3d(radial.x(), radial.y(), 0.0);
  } else if (o.squaredNorm() > p.radius * p.radius) {
    return false;
  }
  const double z_min = p.p0.z(), z_max = p.p1.z();
  if (std::abs(ray.direction.z()) > 1e-18) {
    double t_top = (z_max - ray.origin.z()) / ray.direction.z();
    double t_bottom = (z_min - ray.origin.z()) / ray.direction.z();
    const bool entering_top = t_top < t_bottom;
    if (!entering_top) std::swap(t_top, t_bottom);
    // now t_top is the slab entry, t_bottom the slab exit
    if (t_top > t_enter) {
      t_enter = t_top;
      normal = entering_top ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(0, 0, -1);
      top = entering_top;
    }
    t_exit = std::min(t_exit, t_bottom);
  } else if (ray.origin.z() < z_min || ray.origin.z() > z_max) {
    return false;
  }
  if (t_enter > t_exit || t_enter <= t_min || t_enter >= t_max) return false;
  hit->t = t_enter;
  hit->normal = normal;
  hit->top_cap = top;
  return true;
}

bool IntersectBoard(const Primitive& p, const Ray& ray, double t_min, double t_max, Hit* hit) {
  const Eigen::Vector3d n = p.axes.row(2).transpose();
  const double rate = n.dot(ray.direction);
  if (std::abs(rate) < 1e-12) return false;
  const double t = n.dot(p.p0 - ray.origin) / rate;
  if (t <= t_min || t >= t_max) return false;
  const Eigen::Vector3d x = ray.origin + t * ray.direction - p.p0;
  const double u = p.axes.row(0).dot(x), v = p.axes.row(1).dot(x);
  if (u < p.radii.x() || u > p.radii.y() || v < p.radii.z() || v > p.radius) return false;
  hit->t = t;
  // The front (printed) side is the one the normal points to.
  hit->board_front = rate < 0;
  hit->normal = hit->board_front ? n : Eigen::Vector3d(-n);
  hit->board_uv = {u, v};
  return true;
}

}  // namespace

Primitive MakeCapsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius) {
  Primitive p = Blank(PrimitiveType::kCapsule);
  p.p0 = a;
  p.p1 = b;
  if ((b - a).squaredNorm() < 1e-12) p.p1 = a + Eigen::Vector3d(0, 0, 1e-6);
  p.radius = radius;
  return p;
}

Primitive MakeEllipsoid(const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes_rows, const Eigen::Vector3d& radii) {
  Primitive p = Blank(PrimitiveType::kEllipsoid);
  p.p0 = centre;
  p.axes = axes_rows;
  p.radii = radii;
  return p;
}

bool MakePrism(const Eigen::Vector3d& v0, const Eigen::Vector3d& v1, const Eigen::Vector3d& v2, double thickness,
               Primitive* out) {
  const Eigen::Vector3d cross = (v1 - v0).cross(v2 - v0);
  if (cross.norm() < 1e-6) return false;
  const Eigen::Vector3d n = cross.normalized();
  Primitive p = Blank(PrimitiveType::kPrism);
  const double half = 0.5 * thickness;
  p.planes[0] << n, n.dot(v0) + half;
  p.planes[1] << -n, -n.dot(v0) + half;
  const Eigen::Vector3d v[3] = {v0, v1, v2};
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d& a = v[i];
    const Eigen::Vector3d& b = v[(i + 1) % 3];
    const Eigen::Vector3d& opposite = v[(i + 2) % 3];
    Eigen::Vector3d m = (b - a).cross(n).normalized();
    if (m.dot(opposite - a) > 0) m = -m;
    p.planes[2 + i] << m, m.dot(a);
  }
  // Bounds are derived from the six corners; keep them in p0/p1 for PrimitiveBounds.
  Bounds bounds;
  for (const auto& corner : v) {
    bounds.Extend(corner + half * n);
    bounds.Extend(corner - half * n);
  }
  p.p0 = bounds.min;
  p.p1 = bounds.max;
  *out = p;
  return true;
}

Primitive MakeCylinder(double radius, double z_min, double z_max) {
  Primitive p = Blank(PrimitiveType::kCylinder);
  p.radius = radius;
  p.p0 = {0, 0, z_min};
  p.p1 = {0, 0, z_max};
  p.label = SurfaceLabel::kBackground;
  return p;
}

Primitive MakeBoard(const Eigen::Vector3d& origin, const Eigen::Matrix3d& axes_rows, int squares_x, int squares_y,
                    double square_mm) {
  Primitive p = Blank(PrimitiveType::kBoard);
  p.p0 = origin;
  p.axes = axes_rows;
  // Inner corners run 0..(squares-2)*s; squares start one square before; margin one more.
  p.radii = {-2 * square_mm, square_mm * squares_x, -2 * square_mm};
  p.radius = square_mm * squares_y;
  p.square_mm = square_mm;
  p.label = SurfaceLabel::kBackground;
  return p;
}

Bounds PrimitiveBounds(const Primitive& p) {
  Bounds b;
  switch (p.type) {
    case PrimitiveType::kCapsule:
      b.Extend(p.p0.cwiseMin(p.p1) - Eigen::Vector3d::Constant(p.radius));
      b.Extend(p.p0.cwiseMax(p.p1) + Eigen::Vector3d::Constant(p.radius));
      break;
    case PrimitiveType::kEllipsoid: {
      // Half-extent along world axis k is the norm of row k of (axes^T * diag(radii)).
      const Eigen::Matrix3d m = p.axes.transpose() * p.radii.asDiagonal();
      const Eigen::Vector3d half = m.rowwise().norm();
      b.Extend(p.p0 - half);
      b.Extend(p.p0 + half);
      break;
    }
    case PrimitiveType::kPrism:
      b.Extend(p.p0);
      b.Extend(p.p1);
      break;
    case PrimitiveType::kCylinder:
      b.Extend(Eigen::Vector3d(-p.radius, -p.radius, p.p0.z()));
      b.Extend(Eigen::Vector3d(p.radius, p.radius, p.p1.z()));
      break;
    case PrimitiveType::kBoard:
      for (double u : {p.radii.x(), p.radii.y()}) {
        for (double v : {p.radii.z(), p.radius}) {
          b.Extend(p.p0 + u * p.axes.row(0).transpose() + v * p.axes.row(1).transpose());
        }
      }
      b.min.array() -= 1e-6;
      b.max.array() += 1e-6;
      break;
  }
  return b;
}

bool IntersectPrimitive(const Primitive& p, const Ray& ray, double t_min, double t_max, Hit* hit) {
  switch (p.type) {
    case PrimitiveType::kCapsule: return IntersectCapsule(p, ray, t_min, t_max, hit);
    case PrimitiveType::kEllipsoid: return IntersectEllipsoid(p, ray, t_min, t_max, hit);
    case PrimitiveType::kPrism: return IntersectPrism(p, ray, t_min, t_max, hit);
    case PrimitiveType::kCylinder: return IntersectCylinder(p, ray, t_min, t_max, hit);
    case PrimitiveType::kBoard: return IntersectBoard(p, ray, t_min, t_max, hit);
  }
  return false;
}

bool PrimitiveContains(const Primitive& p, const Eigen::Vector3d& x) {
  switch (p.type) {
    case PrimitiveType::kCapsule: {
      const Eigen::Vector3d ba = p.p1 - p.p0;
      const double s = std::clamp((x - p.p0).dot(ba) / ba.squaredNorm(), 0.0, 1.0);
      return (x - (p.p0 + s * ba)).squaredNorm() <= p.radius * p.radius;
    }
    case PrimitiveType::kEllipsoid: return (p.axes * (x - p.p0)).cwiseQuotient(p.radii).squaredNorm() <= 1.0;
    case PrimitiveType::kPrism:
      for (const auto& plane : p.planes) {
        if (plane.head<3>().dot(x) > plane.w()) return false;
      }
      return true;
    case PrimitiveType::kCylinder:
      return x.head<2>().squaredNorm() <= p.radius * p.radius && x.z() >= p.p0.z() && x.z() <= p.p1.z();
    case PrimitiveType::kBoard: return false;
  }
  return false;
}

}  // namespace panicle3d::simulation
