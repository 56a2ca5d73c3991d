#pragma once
// Convex solids the simulated scene is made of. Every primitive is convex, so a ray's
// first hit is its entry point and "is this voxel centre inside the plant" is an exact
// test against the same geometry the renderer draws: images and truth voxels agree.
#include <array>
#include <cstdint>

#include <Eigen/Core>

namespace panicle3d::simulation {

enum class PrimitiveType : std::uint8_t {
  kCapsule,    // segment a-b swept by a ball of radius r (stems, rachis, branches)
  kEllipsoid,  // centre, orientation, semi-axes (grains)
  kPrism,      // triangle extruded +-thickness/2 along its normal (leaf blades)
  kCylinder,   // vertical cylinder about the z axis (turntable, pot with soil on top)
  kBoard,      // zero-thickness rectangle with a chessboard on its front face
};

// What a primitive stands for in the ground truth.
enum class SurfaceLabel : std::uint8_t { kBackground = 0, kPlant = 1, kPanicle = 2 };

struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;  // unit length
};

struct Hit {
  double t = 0;              // distance along the ray
  Eigen::Vector3d normal;    // unit, pointing out of the solid at the hit
  bool top_cap = false;      // cylinder: hit on its top face (soil of the pot)
  Eigen::Vector2d board_uv;  // board: hit in board coordinates, mm
  bool board_front = false;  // board: the ray came from the printed side
};

struct Primitive {
  PrimitiveType type;
  SurfaceLabel label;
  std::uint32_t object_id;       // organ (one leaf, one grain, ...) for anti-aliasing edges
  std::uint16_t panicle = 0;     // panicle organs: their panicle's 1-based id; else 0
  std::array<float, 3> rgb;      // base colour, linear 0..1
  std::array<float, 3> top_rgb;  // cylinder top face colour
  // Geometry, by type:
  //  capsule:   p0 = a, p1 = b, radius
  //  ellipsoid: p0 = centre, axes (rows = unit axes), radii
  //  prism:     planes[0..4] (unit normal, offset): inside iff n.x <= offset for all
  //  cylinder:  radius, z_min = p0.z, z_max = p1.z (axis through x = y = 0)
  //  board:     p0 = origin (first inner corner), axes rows 0/1 = board x/y, row 2 = front
  //             normal, radii = (u_min, u_max, v_min), radius = v_max (mm, board frame)
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
  Eigen::Vector3d p1 = Eigen::Vector3d::Zero();
  double radius = 0;
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d radii = Eigen::Vector3d::Ones();
  std::array<Eigen::Vector4d, 5> planes;
  double square_mm = 0;  // board: chessboard square size
};

Primitive MakeCapsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius);
Primitive MakeEllipsoid(const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes_rows, const Eigen::Vector3d& radii);
// Returns false (and leaves `out` untouched) for a degenerate triangle.
bool MakePrism(const Eigen::Vector3d& v0, const Eigen::Vector3d& v1, const Eigen::Vector3d& v2, double thickness,
               Primitive* out);
Primitive MakeCylinder(double radius, double z_min, double z_max);
// A chessboard of squares_x by squares_y squares of square_mm, inner corner (0,0) at
// `origin`, with a one-square white margin. axes_rows: board x, board y, front normal.
Primitive MakeBoard(const Eigen::Vector3d& origin, const Eigen::Matrix3d& axes_rows, int squares_x, int squares_y,
                    double square_mm);

struct Bounds {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(1e300);
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-1e300);
  void Extend(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void Extend(const Bounds& b) {
    min = min.cwiseMin(b.min);
    max = max.cwiseMax(b.max);
  }
  Eigen::Vector3d Centre() const { return 0.5 * (min + max); }
};

Bounds PrimitiveBounds(const Primitive& primitive);
// First entry of the ray into the primitive with t in (t_min, t_max); false if none.
bool IntersectPrimitive(const Primitive& primitive, const Ray& ray, double t_min, double t_max, Hit* hit);
// Whether a point lies inside the solid (boards have no inside).
bool PrimitiveContains(const Primitive& primitive, const Eigen::Vector3d& point);

}  // namespace panicle3d::simulation
