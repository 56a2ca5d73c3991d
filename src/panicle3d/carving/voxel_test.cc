// First, so that these pragmas cover the intrinsics' definitions: GCC 12 warns of the
// undefined operand inside many AVX-512 intrinsics (GCC bug 105593, fixed in 13). Keep it
// above the other includes: a header included earlier could bring immintrin.h unguarded.
#if defined(__x86_64__) && defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#define PANICLE3D_HAVE_AVX2_KERNEL 1
#endif

#include "panicle3d/carving/voxel_test.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdlib>

#include "panicle3d/core/error.h"

namespace panicle3d::carving {
namespace {

// A-priori bound on how far the SIMD kernels' float value of x + 0.5 (and y + 0.5)
// can be from the exact one, for lanes it is sure of, doubled. u = 2^-24 is the float
// unit roundoff, rho^2 = max_r2, Z = min_depth_mm, W = 3 M s the largest camera-frame
// offset from the anchor (M = max_offset, s the largest step component). The kernel
// evaluates x = X0 + (ox - X0 oz) / (Z0 + oz), with (X0, Y0, Z0) the anchor's normalised
// coordinates and depth (double, rounded once) and o the offset (two float FMAs and a
// product of rounded steps, |error| <= 12uMs), so the large anchor coordinates are rounded once
// instead of in every operation:
//  - the correction X0 - x = (x oz - ox) / Z0 is at most C = W(1 + rho)/Z (the kernel
//    takes the exact path when the anchor's depth Z0 < Z), so |X0| <= rho' = rho + C;
//  - numerator within 18uMs(1 + rho'), denominator within 2u + 15uMs/Z relative, the
//    correction within 18uMs(1 + rho')/Z + C(3u + 15uMs/Z);
//  - x within e = u rho' (X0) + that + u(rho + C) (the fma's rounding);
//  - the distortion polynomial moves e by at most its Lipschitz constant L on
//    r^2 <= rho^2, and its own FMAs add at most 8u(A + rho K') (A its absolute-value
//    evaluation, K' the radial derivative terms);
//  - the pixel fma with the rounded focal length and centre adds 2u(f A + |c| + 1);
//  - the double reference and the double anchor are each within 4d G of the exact point
//    (d = 2^-53, G = |first| + 3 D s over the whole grid of largest dimension D), which
//    moves the pixel by f L 16 d G (1 + rho) / Z, and the reference's projection rounds
//    by at most 10d(f A + |c| + 1).
// The sure lanes' exact r^2 <= rho^2 holds because max_r2 leaves 8 rho e + 8 e^2 (and
// the float r^2's own rounding) below rho^2. The margins are twice the bound.
SinglePrecisionFilter MakeSinglePrecisionFilter(const CarvingView& view, const GridInView& g, const VoxelGrid& grid,
                                                double margin_scale) {
  SinglePrecisionFilter f;
  const Camera& c = view.camera();
  const double z_centre = view.ToCamera(grid.origin_mm + grid.dims.cast<double>() * (0.5 * grid.voxel_mm)).z();
  if (!(z_centre > 0) || !(c.fx > 0) || !(c.fy > 0)) return f;  // the plant is not in front: no shortcut
  const double u = std::ldexp(1.0, -24);
  f.max_offset = 16;
  f.min_depth_mm = float(0.25 * z_centre);
  // 1.25 x the image's half-diagonal in normalised pinhole coordinates: voxels projecting
  // beyond it (outside the image) take the exact test.
  const double hx = (std::max(c.cx, c.width - c.cx) + 1.0) / c.fx, hy = (std::max(c.cy, c.height - c.cy) + 1.0) / c.fy;
  const double rho = 1.25 * std::sqrt(hx * hx + hy * hy), r2 = rho * rho;
  const double step = std::max(
      {g.step_i.lpNorm<Eigen::Infinity>(), g.step_j.lpNorm<Eigen::Infinity>(), g.step_k.lpNorm<Eigen::Infinity>()});
  const double ms = f.max_offset * step, z = f.min_depth_mm;
  // A sure lane has |x| <= rho, so its anchor |X0| <= rho + c_max.
  const double c_max = 3 * ms * (1 + rho) / z, anchor_rho = rho + c_max;
  const double correction = 18 * u * ms * (1 + anchor_rho) / z + c_max * (3 * u + 15 * u * ms / z);
  const double e = (u * anchor_rho + correction + u * (rho + c_max)) * (1 + 1e-3);
  // A float r^2 below this is an exact r^2 below r2 (see above).
  f.max_r2 = float((r2 - 8 * rho * e - 8 * e * e) / (1 + 8 * u));
  const double d = std::ldexp(1.0, -53);
  const double extent = g.first.lpNorm<Eigen::Infinity>() + 3.0 * grid.dims.maxCoeff() * step;
  const DistortionBound bound = BoundDistortion(c, r2);
  const double evaluation = bound.magnitude, lipschitz = bound.lipschitz;
  const double rounding = FloatDistortionRounding(bound, rho);
  const auto margin = [&](double focal, double centre) {
    const double reference =
        focal * lipschitz * 16 * d * extent * (1 + rho) / z + 10 * d * (focal * evaluation + std::abs(centre) + 1);
    const double bound =
        focal * (lipschitz * e + rounding) + 2 * u * (focal * evaluation + std::abs(centre) + 1) + reference;
    return 2 * bound;
  };
  const double mu = margin(c.fx, c.cx), mv = margin(c.fy, c.cy);
  // Beyond these the float pixel grid is too coarse for the shortcut to decide anything.
  const double largest_pixel = std::max(c.fx, c.fy) * evaluation + std::max(std::abs(c.cx), std::abs(c.cy));
  if (!(mu < 0.05 && mv < 0.05) || !(largest_pixel < std::ldexp(1.0, 22)) || !std::isfinite(e) || !(f.max_r2 > 0)) {
    return f;
  }
  f.margin_u = float(std::max(mu * margin_scale, 0.0));
  f.margin_v = float(std::max(mv * margin_scale, 0.0));
  f.usable = true;
  return f;
}

int KeepSurvivorsScalar(const CarvingView& view, const GridInView& in_view, bool outside_image_carves, std::int32_t* i,
                        std::int32_t* j, std::int32_t* k, int n) {
  int kept = 0;
  int row_j = 0, row_k = 0;
  Eigen::Vector3d row_start = in_view.RowStart(row_j, row_k);
  for (int a = 0; a < n; ++a) {
    if (j[a] != row_j || k[a] != row_k) {  // leaves list their voxels row by row
      row_j = j[a];
      row_k = k[a];
      row_start = in_view.RowStart(row_j, row_k);
    }
    const bool survives = Survives(view, in_view.At(row_start, i[a]), outside_image_carves);
    i[kept] = i[a];
    j[kept] = j[a];
    k[kept] = k[a];
    kept += survives;
  }
  return kept;
}

#ifdef PANICLE3D_HAVE_AVX2_KERNEL
// For each 8-bit survivor mask, the lane indices moving the surviving 32-bit lanes to the
// front in order (vpermd), as bytes.
struct CompactTable {
  alignas(8) std::uint8_t rows[256][8];
  CompactTable() {
    for (int mask = 0; mask < 256; ++mask) {
      int out = 0;
      for (int lane = 0; lane < 8; ++lane)
        if ((mask >> lane) & 1) rows[mask][out++] = std::uint8_t(lane);
      for (; out < 8; ++out) rows[mask][out] = 0;
    }
  }
};
const CompactTable kCompactTable;

// The lens coefficients in float, rounded once for every SIMD width.
struct LensFloats {
  float k1, k2, k3, p1, p2, two_p1, two_p2;
};
LensFloats LensFloatsOf(const Camera& cam) {
  return {float(cam.k1), float(cam.k2),     float(cam.k3),    float(cam.p1),
          float(cam.p2), float(2 * cam.p1), float(2 * cam.p2)};
}

// OpenCV's distortion of normalised coordinates, eight at a time in float (the voxel test
// and the corner bounds; their error bounds assume exactly these operations, and Distort16
// must stay the same operations sixteen at a time).
struct FloatDistortion {
  __m256 one, k1, k2, k3, p1, p2, two_p1, two_p2;
};
__attribute__((target("avx2,fma"))) inline FloatDistortion MakeFloatDistortion(const LensFloats& l) {
  return {_mm256_set1_ps(1.0f), _mm256_set1_ps(l.k1), _mm256_set1_ps(l.k2),     _mm256_set1_ps(l.k3),
          _mm256_set1_ps(l.p1), _mm256_set1_ps(l.p2), _mm256_set1_ps(l.two_p1), _mm256_set1_ps(l.two_p2)};
}
__attribute__((target("avx2,fma"))) inline void Distort(const FloatDistortion& c, __m256 x, __m256 y, __m256 r2,
                                                        __m256* dx, __m256* dy) {
  const __m256 radial = _mm256_fmadd_ps(r2, _mm256_fmadd_ps(r2, _mm256_fmadd_ps(r2, c.k3, c.k2), c.k1), c.one);
  const __m256 xy = _mm256_mul_ps(x, y);
  *dx = _mm256_fmadd_ps(
      x, radial, _mm256_fmadd_ps(c.two_p1, xy, _mm256_mul_ps(c.p2, _mm256_fmadd_ps(_mm256_add_ps(x, x), x, r2))));
  *dy = _mm256_fmadd_ps(
      y, radial, _mm256_fmadd_ps(c.p1, _mm256_fmadd_ps(_mm256_add_ps(y, y), y, r2), _mm256_mul_ps(c.two_p2, xy)));
}

// Distort over arrays, with r^2 as the kernels compute it (DistortAsKernel).
__attribute__((target("avx2,fma"))) void DistortPoints8(const Camera& camera, const float* x, const float* y, int n,
                                                        float* dx, float* dy) {
  const FloatDistortion c = MakeFloatDistortion(LensFloatsOf(camera));
  for (int a = 0; a < n; a += 8) {
    const __m256 px = _mm256_loadu_ps(x + a), py = _mm256_loadu_ps(y + a);
    const __m256 r2 = _mm256_fmadd_ps(px, px, _mm256_mul_ps(py, py));
    __m256 qx, qy;
    Distort(c, px, py, r2, &qx, &qy);
    _mm256_storeu_ps(dx + a, qx);
    _mm256_storeu_ps(dy + a, qy);
  }
}

// All-ones in the lanes of `valid` whose pixel (bx, by) (box coordinates, inside the box
// there) is silhouette, else zero; other lanes read word 0.
// Bit 8 * (by & 7) + (bx & 7) of tile (by >> 3, bx >> 3): 32-bit word 2 * tile + bit / 32.
__attribute__((target("avx2,fma"))) inline __m256i MaskBits(const int* words, __m256i bx, __m256i by, __m256i valid,
                                                            __m256i tiles_per_row) {
  const __m256i one = _mm256_set1_epi32(1), three = _mm256_set1_epi32(3), seven = _mm256_set1_epi32(7);
  const __m256i tile =
      _mm256_add_epi32(_mm256_mullo_epi32(_mm256_srli_epi32(by, 3), tiles_per_row), _mm256_srli_epi32(bx, 3));
  const __m256i word = _mm256_and_si256(valid, _mm256_add_epi32(_mm256_slli_epi32(tile, 1),
                                                                _mm256_and_si256(_mm256_srli_epi32(by, 2), one)));
  const __m256i shift = _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(by, three), 3), _mm256_and_si256(bx, seven));
  const __m256i bits = _mm256_srlv_epi32(_mm256_i32gather_epi32(words, word, 4), shift);
  return _mm256_srai_epi32(_mm256_slli_epi32(bits, 31), 31);
}

// What both SIMD kernels broadcast, rounded to float here once so that they compute with
// the same constants: the anchor voxel (the first), its normalised coordinates and depth
// (double, rounded once), the float steps, the pixel map (with the floor's + 0.5), the
// filter's limits, the foreground box and the mask's tiles as 32-bit words.
struct KernelScalars {
  std::int32_t i0, j0, k0;
  float x0, y0, z0;
  float step[3][3];  // step[i, j, k][x, y, z], camera frame
  float fx, fy, cx_half, cy_half;
  LensFloats lens;
  float min_depth, max_r2, margin_u, margin_v, far_u, far_v;
  int max_offset;
  int box_x, box_y, box_w, box_h, width, height, tiles_per_row;
  const int* words;
};

// False when the anchor (i0, j0, k0) is nearer than the filter's depth limit: the bound
// assumes it is as far in front as a sure lane (|X0 - x| <= C), so the caller tests exactly.
// (Inlined: a paper-scale carving runs the kernels millions of times, on tens of voxels.)
__attribute__((always_inline)) inline bool KernelScalarsFor(const CarvingView& view, const GridInView& g,
                                                            std::int32_t i0, std::int32_t j0, std::int32_t k0,
                                                            KernelScalars* c) {
  const SinglePrecisionFilter& f = g.filter;
  const Camera& cam = view.camera();
  const Eigen::Vector3d anchor = g.At(g.RowStart(j0, k0), i0);
  if (!(anchor.z() >= f.min_depth_mm)) return false;
  c->i0 = i0;
  c->j0 = j0;
  c->k0 = k0;
  c->x0 = float(anchor.x() / anchor.z());
  c->y0 = float(anchor.y() / anchor.z());
  c->z0 = float(anchor.z());
  const Eigen::Vector3d* steps[3] = {&g.step_i, &g.step_j, &g.step_k};
  for (int axis = 0; axis < 3; ++axis)
    for (int component = 0; component < 3; ++component) c->step[axis][component] = float((*steps[axis])[component]);
  c->fx = float(cam.fx);
  c->fy = float(cam.fy);
  c->cx_half = float(cam.cx + 0.5);
  c->cy_half = float(cam.cy + 0.5);
  c->lens = LensFloatsOf(cam);
  c->min_depth = f.min_depth_mm;
  c->max_r2 = f.max_r2;
  c->margin_u = f.margin_u;
  c->margin_v = f.margin_v;
  c->far_u = 1.0f - f.margin_u;
  c->far_v = 1.0f - f.margin_v;
  c->max_offset = f.max_offset;
  const cv::Rect& box = view.box();
  c->box_x = box.x;
  c->box_y = box.y;
  c->box_w = box.width;
  c->box_h = box.height;
  c->width = cam.width;
  c->height = cam.height;
  c->tiles_per_row = view.tiles_per_row();
  // The 64-bit tiles read as pairs of 32-bit words (little endian: bits 0-31 first); an
  // empty view reads a zero pair.
  static const std::uint64_t kNoTiles = 0;
  c->words = reinterpret_cast<const int*>(box.empty() ? &kNoTiles : view.tiles());
  return true;
}

// Survives for eight voxels in single precision (FMA allowed: only the margins matter),
// relative to the anchor voxel (i[0], j[0], k[0]) whose camera-frame centre and normalised
// coordinates are computed in double. Lanes the filter is sure of are decided from the
// float pixel, which is then the double one (see MakeSinglePrecisionFilter); lanes unsure
// of one pixel coordinate only, by the two pixels it may be when they agree (sparing them
// the double-precision test); the rest run Survives.
// Survives (the scalar path's FMA-free double operations, -ffp-contract=off) is inlined
// here for the unsure lanes and must round as KeepSurvivorsScalar does.
template <bool kNearFirst>
__attribute__((target("avx2,fma"))) int KeepSurvivorsFiltered(const CarvingView& view, const GridInView& g,
                                                              bool outside_image_carves, std::int32_t* i,
                                                              std::int32_t* j, std::int32_t* k, int n,
                                                              VoxelTestStats* counts) {
  counts->avx2_lanes += n;
  KernelScalars c;
  if (!KernelScalarsFor(view, g, i[0], j[0], k[0], &c)) {
    counts->exact_lanes += n;
    return KeepSurvivorsScalar(view, g, outside_image_carves, i, j, k, n);
  }
  std::int64_t unsure_count = 0, two_pixel_count = 0;
  const __m256 x0 = _mm256_set1_ps(c.x0), y0 = _mm256_set1_ps(c.y0), z0 = _mm256_set1_ps(c.z0);
  const __m256 si_x = _mm256_set1_ps(c.step[0][0]), si_y = _mm256_set1_ps(c.step[0][1]),
               si_z = _mm256_set1_ps(c.step[0][2]);
  const __m256 sj_x = _mm256_set1_ps(c.step[1][0]), sj_y = _mm256_set1_ps(c.step[1][1]),
               sj_z = _mm256_set1_ps(c.step[1][2]);
  const __m256 sk_x = _mm256_set1_ps(c.step[2][0]), sk_y = _mm256_set1_ps(c.step[2][1]),
               sk_z = _mm256_set1_ps(c.step[2][2]);
  const __m256 fx = _mm256_set1_ps(c.fx), fy = _mm256_set1_ps(c.fy), cx_half = _mm256_set1_ps(c.cx_half),
               cy_half = _mm256_set1_ps(c.cy_half);
  const FloatDistortion distortion = MakeFloatDistortion(c.lens);
  const __m256 one = _mm256_set1_ps(1.0f), min_depth = _mm256_set1_ps(c.min_depth), max_r2 = _mm256_set1_ps(c.max_r2),
               margin_u = _mm256_set1_ps(c.margin_u), margin_v = _mm256_set1_ps(c.margin_v),
               far_u = _mm256_set1_ps(c.far_u), far_v = _mm256_set1_ps(c.far_v);
  const __m256i i0 = _mm256_set1_epi32(c.i0), j0 = _mm256_set1_epi32(c.j0), k0 = _mm256_set1_epi32(c.k0),
                max_offset = _mm256_set1_epi32(c.max_offset);
  const __m256i box_x = _mm256_set1_epi32(c.box_x), box_y = _mm256_set1_epi32(c.box_y),
                box_w = _mm256_set1_epi32(c.box_w), box_h = _mm256_set1_epi32(c.box_h);
  const __m256i width = _mm256_set1_epi32(c.width), height = _mm256_set1_epi32(c.height),
                minus_one = _mm256_set1_epi32(-1), tiles_per_row = _mm256_set1_epi32(c.tiles_per_row);
  const int* words = c.words;
  const int unseen_lanes = outside_image_carves ? 0 : 0xFF;
  int kept = 0;
  for (int a = 0; a < n; a += 8) {
    const __m256i i8 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(i + a));
    const __m256i j8 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(j + a));
    const __m256i k8 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(k + a));
    const __m256i di = _mm256_sub_epi32(i8, i0), dj = _mm256_sub_epi32(j8, j0), dk = _mm256_sub_epi32(k8, k0);
    // Leaves promise their voxels are near the first one (kNearFirst): no per-lane check.
    __m256i far_from_anchor = _mm256_setzero_si256();
    if (!kNearFirst) {
      far_from_anchor = _mm256_or_si256(_mm256_or_si256(_mm256_cmpgt_epi32(_mm256_abs_epi32(di), max_offset),
                                                        _mm256_cmpgt_epi32(_mm256_abs_epi32(dj), max_offset)),
                                        _mm256_cmpgt_epi32(_mm256_abs_epi32(dk), max_offset));
    }
    const __m256 fi = _mm256_cvtepi32_ps(di), fj = _mm256_cvtepi32_ps(dj), fk = _mm256_cvtepi32_ps(dk);
    const __m256 ox = _mm256_fmadd_ps(fi, si_x, _mm256_fmadd_ps(fj, sj_x, _mm256_mul_ps(fk, sk_x)));
    const __m256 oy = _mm256_fmadd_ps(fi, si_y, _mm256_fmadd_ps(fj, sj_y, _mm256_mul_ps(fk, sk_y)));
    const __m256 oz = _mm256_fmadd_ps(fi, si_z, _mm256_fmadd_ps(fj, sj_z, _mm256_mul_ps(fk, sk_z)));
    const __m256 qz = _mm256_add_ps(z0, oz);
    const __m256 inv_z = _mm256_div_ps(one, qz);
    const __m256 x = _mm256_fmadd_ps(_mm256_fnmadd_ps(x0, oz, ox), inv_z, x0);
    const __m256 y = _mm256_fmadd_ps(_mm256_fnmadd_ps(y0, oz, oy), inv_z, y0);
    const __m256 r2 = _mm256_fmadd_ps(x, x, _mm256_mul_ps(y, y));
    __m256 dx, dy;
    Distort(distortion, x, y, r2, &dx, &dy);
    const __m256 tu = _mm256_fmadd_ps(fx, dx, cx_half), tv = _mm256_fmadd_ps(fy, dy, cy_half);
    const __m256 pu = _mm256_floor_ps(tu), pv = _mm256_floor_ps(tv);
    const __m256 frac_u = _mm256_sub_ps(tu, pu), frac_v = _mm256_sub_ps(tv, pv);
    // Unordered compares: a NaN anywhere makes the lane unsure. Lanes outside the bound's
    // conditions are unsure of everything; the others only of a pixel coordinate whose
    // fraction is within its margin of a border, and then only between that pixel and
    // its neighbour across the border.
    const __m256i unbounded =
        _mm256_or_si256(_mm256_castps_si256(_mm256_or_ps(_mm256_cmp_ps(qz, min_depth, _CMP_NGE_UQ),
                                                         _mm256_cmp_ps(r2, max_r2, _CMP_NLE_UQ))),
                        far_from_anchor);
    const __m256i low_u = _mm256_castps_si256(_mm256_cmp_ps(frac_u, margin_u, _CMP_NGE_UQ)),
                  high_u = _mm256_castps_si256(_mm256_cmp_ps(frac_u, far_u, _CMP_NLE_UQ)),
                  low_v = _mm256_castps_si256(_mm256_cmp_ps(frac_v, margin_v, _CMP_NGE_UQ)),
                  high_v = _mm256_castps_si256(_mm256_cmp_ps(frac_v, far_v, _CMP_NLE_UQ));
    const __m256i unsure =
        _mm256_or_si256(unbounded, _mm256_or_si256(_mm256_or_si256(low_u, high_u), _mm256_or_si256(low_v, high_v)));
    // Lanes within the bound's conditions (all lanes read below, sure or two-pixel) have
    // |pixel| well below 2^24 (r2 <= max_r2), so the conversion is exact.
    const __m256i u = _mm256_cvttps_epi32(pu), v = _mm256_cvttps_epi32(pv);
    const __m256i bx = _mm256_sub_epi32(u, box_x), by = _mm256_sub_epi32(v, box_y);
    // The foreground box lies inside the image: a lane in it is in the image.
    const __m256i in_box =
        _mm256_and_si256(_mm256_and_si256(_mm256_cmpgt_epi32(bx, minus_one), _mm256_cmpgt_epi32(by, minus_one)),
                         _mm256_and_si256(_mm256_cmpgt_epi32(box_w, bx), _mm256_cmpgt_epi32(box_h, by)));
    const __m256i readable = _mm256_andnot_si256(unsure, in_box);
    const __m256i foreground = _mm256_and_si256(in_box, MaskBits(words, bx, by, in_box, tiles_per_row));
    const int live_lanes = n - a >= 8 ? 0xFF : (1 << (n - a)) - 1;
    int unsure_lanes = _mm256_movemask_ps(_mm256_castsi256_ps(unsure)) & live_lanes;
    // Only lanes outside the box can be outside the image (and then survive unseen).
    int unseen = 0;
    if (unseen_lanes != 0 && (~_mm256_movemask_ps(_mm256_castsi256_ps(in_box)) & live_lanes) != 0) {
      const __m256i in_image =
          _mm256_and_si256(_mm256_and_si256(_mm256_cmpgt_epi32(u, minus_one), _mm256_cmpgt_epi32(v, minus_one)),
                           _mm256_and_si256(_mm256_cmpgt_epi32(width, u), _mm256_cmpgt_epi32(height, v)));
      unseen = ~_mm256_movemask_ps(_mm256_castsi256_ps(in_image)) & unseen_lanes;
    }
    int survivors = (_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_and_si256(readable, foreground))) | unseen) &
                    live_lanes & ~unsure_lanes;
    if (unsure_lanes != 0) {
      // A lane unsure of one coordinate only, with both candidate pixels in the box
      // (inside the image), is decided when the two pixels agree: the double-precision
      // pixel is one of them.
      const __m256i du = _mm256_sub_epi32(low_u, high_u), dv = _mm256_sub_epi32(low_v, high_v);  // -1, 0, +1
      const __m256i unsure_u = _mm256_or_si256(low_u, high_u), unsure_v = _mm256_or_si256(low_v, high_v);
      const __m256i bx2 = _mm256_add_epi32(bx, du), by2 = _mm256_add_epi32(by, dv);
      const __m256i in_box2 =
          _mm256_and_si256(_mm256_and_si256(_mm256_cmpgt_epi32(bx2, minus_one), _mm256_cmpgt_epi32(by2, minus_one)),
                           _mm256_and_si256(_mm256_cmpgt_epi32(box_w, bx2), _mm256_cmpgt_epi32(box_h, by2)));
      // (A margin of 0.5 or more would let a lane be near both borders: then it is not.)
      const __m256i one_coordinate =
          _mm256_andnot_si256(_mm256_or_si256(_mm256_and_si256(low_u, high_u), _mm256_and_si256(low_v, high_v)),
                              _mm256_xor_si256(unsure_u, unsure_v));
      const __m256i candidates =
          _mm256_andnot_si256(unbounded, _mm256_and_si256(one_coordinate, _mm256_and_si256(in_box, in_box2)));
      const __m256i foreground2 = _mm256_and_si256(candidates, MaskBits(words, bx2, by2, candidates, tiles_per_row));
      const __m256i agree = _mm256_andnot_si256(_mm256_xor_si256(foreground, foreground2), candidates);
      const int decided = _mm256_movemask_ps(_mm256_castsi256_ps(agree)) & unsure_lanes;
      survivors |= _mm256_movemask_ps(_mm256_castsi256_ps(foreground)) & decided;
      unsure_lanes &= ~decided;
      two_pixel_count += __builtin_popcount(unsigned(decided));
    }
    unsure_count += __builtin_popcount(unsigned(unsure_lanes));
    for (int lanes = unsure_lanes; lanes != 0; lanes &= lanes - 1) {
      const int lane = __builtin_ctz(unsigned(lanes)), b = a + lane;
      if (Survives(view, g.At(g.RowStart(j[b], k[b]), i[b]), outside_image_carves)) survivors |= 1 << lane;
    }
    // Compact the survivors' coordinates in registers; the 32-byte stores end at most at
    // lane a + 7, inside what this step has read.
    const __m256i order =
        _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(kCompactTable.rows[survivors])));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(i + kept), _mm256_permutevar8x32_epi32(i8, order));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(j + kept), _mm256_permutevar8x32_epi32(j8, order));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(k + kept), _mm256_permutevar8x32_epi32(k8, order));
    kept += __builtin_popcount(unsigned(survivors));
  }
  counts->exact_lanes += unsure_count;
  counts->two_pixel_lanes += two_pixel_count;
  return kept;
}

// The eight-wide kernel's operations sixteen lanes at a time with AVX-512 (F, DQ): the
// same IEEE roundings lane by lane (FMA, division, floor), so the same error bound and the
// same answers; comparisons yield mask registers and survivors leave by vpcompressd.
struct FloatDistortion16 {
  __m512 one, k1, k2, k3, p1, p2, two_p1, two_p2;
};
__attribute__((target("avx512f,avx512dq,avx2,fma"))) inline FloatDistortion16 MakeFloatDistortion16(
    const LensFloats& l) {
  return {_mm512_set1_ps(1.0f), _mm512_set1_ps(l.k1), _mm512_set1_ps(l.k2),     _mm512_set1_ps(l.k3),
          _mm512_set1_ps(l.p1), _mm512_set1_ps(l.p2), _mm512_set1_ps(l.two_p1), _mm512_set1_ps(l.two_p2)};
}
__attribute__((target("avx512f,avx512dq,avx2,fma"))) inline void Distort16(const FloatDistortion16& c, __m512 x,
                                                                           __m512 y, __m512 r2, __m512* dx,
                                                                           __m512* dy) {
  const __m512 radial = _mm512_fmadd_ps(r2, _mm512_fmadd_ps(r2, _mm512_fmadd_ps(r2, c.k3, c.k2), c.k1), c.one);
  const __m512 xy = _mm512_mul_ps(x, y);
  *dx = _mm512_fmadd_ps(
      x, radial, _mm512_fmadd_ps(c.two_p1, xy, _mm512_mul_ps(c.p2, _mm512_fmadd_ps(_mm512_add_ps(x, x), x, r2))));
  *dy = _mm512_fmadd_ps(
      y, radial, _mm512_fmadd_ps(c.p1, _mm512_fmadd_ps(_mm512_add_ps(y, y), y, r2), _mm512_mul_ps(c.two_p2, xy)));
}

// DistortPoints8 sixteen lanes at a time.
__attribute__((target("avx512f,avx512dq,avx2,fma"))) void DistortPoints16(const Camera& camera, const float* x,
                                                                          const float* y, int n, float* dx, float* dy) {
  const FloatDistortion16 c = MakeFloatDistortion16(LensFloatsOf(camera));
  for (int a = 0; a < n; a += 16) {
    const __m512 px = _mm512_loadu_ps(x + a), py = _mm512_loadu_ps(y + a);
    const __m512 r2 = _mm512_fmadd_ps(px, px, _mm512_mul_ps(py, py));
    __m512 qx, qy;
    Distort16(c, px, py, r2, &qx, &qy);
    _mm512_storeu_ps(dx + a, qx);
    _mm512_storeu_ps(dy + a, qy);
  }
}

__attribute__((target("avx512f,avx512dq,avx2,fma"))) inline __mmask16 MaskBits16(const int* words, __m512i bx,
                                                                                 __m512i by, __mmask16 valid,
                                                                                 __m512i tiles_per_row) {
  const __m512i one = _mm512_set1_epi32(1), three = _mm512_set1_epi32(3), seven = _mm512_set1_epi32(7);
  const __m512i tile =
      _mm512_add_epi32(_mm512_mullo_epi32(_mm512_srli_epi32(by, 3), tiles_per_row), _mm512_srli_epi32(bx, 3));
  const __m512i word = _mm512_add_epi32(_mm512_slli_epi32(tile, 1), _mm512_and_si512(_mm512_srli_epi32(by, 2), one));
  const __m512i shift = _mm512_or_si512(_mm512_slli_epi32(_mm512_and_si512(by, three), 3), _mm512_and_si512(bx, seven));
  const __m512i gathered = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), valid, word, words, 4);
  return _mm512_mask_test_epi32_mask(valid, _mm512_srlv_epi32(gathered, shift), one);
}

// Lanes whose (x, y) lies in [0, w) x [0, h) (w, h >= 0): negative x wraps above w unsigned.
__attribute__((target("avx512f,avx512dq,avx2,fma"))) inline __mmask16 InRange16(__m512i x, __m512i y, __m512i w,
                                                                                __m512i h) {
  return __mmask16(_mm512_cmplt_epu32_mask(x, w) & _mm512_cmplt_epu32_mask(y, h));
}

template <bool kNearFirst>
__attribute__((target("avx512f,avx512dq,avx2,fma"))) int KeepSurvivorsFiltered16(
    const CarvingView& view, const GridInView& g, bool outside_image_carves, std::int32_t* i, std::int32_t* j,
    std::int32_t* k, int n, VoxelTestStats* counts) {
  counts->avx512_lanes += n;
  KernelScalars c;
  if (!KernelScalarsFor(view, g, i[0], j[0], k[0], &c)) {
    counts->exact_lanes += n;
    return KeepSurvivorsScalar(view, g, outside_image_carves, i, j, k, n);
  }
  std::int64_t unsure_count = 0, two_pixel_count = 0;
  const __m512 x0 = _mm512_set1_ps(c.x0), y0 = _mm512_set1_ps(c.y0), z0 = _mm512_set1_ps(c.z0);
  const __m512 si_x = _mm512_set1_ps(c.step[0][0]), si_y = _mm512_set1_ps(c.step[0][1]),
               si_z = _mm512_set1_ps(c.step[0][2]);
  const __m512 sj_x = _mm512_set1_ps(c.step[1][0]), sj_y = _mm512_set1_ps(c.step[1][1]),
               sj_z = _mm512_set1_ps(c.step[1][2]);
  const __m512 sk_x = _mm512_set1_ps(c.step[2][0]), sk_y = _mm512_set1_ps(c.step[2][1]),
               sk_z = _mm512_set1_ps(c.step[2][2]);
  const __m512 fx = _mm512_set1_ps(c.fx), fy = _mm512_set1_ps(c.fy), cx_half = _mm512_set1_ps(c.cx_half),
               cy_half = _mm512_set1_ps(c.cy_half);
  const FloatDistortion16 distortion = MakeFloatDistortion16(c.lens);
  const __m512 one = _mm512_set1_ps(1.0f), min_depth = _mm512_set1_ps(c.min_depth), max_r2 = _mm512_set1_ps(c.max_r2),
               margin_u = _mm512_set1_ps(c.margin_u), margin_v = _mm512_set1_ps(c.margin_v),
               far_u = _mm512_set1_ps(c.far_u), far_v = _mm512_set1_ps(c.far_v);
  const __m512i i0 = _mm512_set1_epi32(c.i0), j0 = _mm512_set1_epi32(c.j0), k0 = _mm512_set1_epi32(c.k0),
                max_offset = _mm512_set1_epi32(c.max_offset), twice_max_offset = _mm512_set1_epi32(2 * c.max_offset),
                one_i = _mm512_set1_epi32(1);
  const __m512i box_x = _mm512_set1_epi32(c.box_x), box_y = _mm512_set1_epi32(c.box_y),
                box_w = _mm512_set1_epi32(c.box_w), box_h = _mm512_set1_epi32(c.box_h);
  const __m512i width = _mm512_set1_epi32(c.width), height = _mm512_set1_epi32(c.height),
                tiles_per_row = _mm512_set1_epi32(c.tiles_per_row);
  const int* words = c.words;
  const __mmask16 unseen_lanes = outside_image_carves ? 0 : 0xFFFF;
  int kept = 0;
  for (int a = 0; a < n; a += 16) {
    const __mmask16 live = n - a >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << (n - a)) - 1);
    const __m512i i16 = _mm512_loadu_si512(i + a), j16 = _mm512_loadu_si512(j + a), k16 = _mm512_loadu_si512(k + a);
    const __m512i di = _mm512_sub_epi32(i16, i0), dj = _mm512_sub_epi32(j16, j0), dk = _mm512_sub_epi32(k16, k0);
    __mmask16 far_from_anchor = 0;
    if (!kNearFirst) {
      // |d| > M iff d + M > 2M unsigned (|d| < 2^30).
      far_from_anchor = _mm512_cmpgt_epu32_mask(_mm512_add_epi32(di, max_offset), twice_max_offset) |
                        _mm512_cmpgt_epu32_mask(_mm512_add_epi32(dj, max_offset), twice_max_offset) |
                        _mm512_cmpgt_epu32_mask(_mm512_add_epi32(dk, max_offset), twice_max_offset);
    }
    const __m512 fi = _mm512_cvtepi32_ps(di), fj = _mm512_cvtepi32_ps(dj), fk = _mm512_cvtepi32_ps(dk);
    const __m512 ox = _mm512_fmadd_ps(fi, si_x, _mm512_fmadd_ps(fj, sj_x, _mm512_mul_ps(fk, sk_x)));
    const __m512 oy = _mm512_fmadd_ps(fi, si_y, _mm512_fmadd_ps(fj, sj_y, _mm512_mul_ps(fk, sk_y)));
    const __m512 oz = _mm512_fmadd_ps(fi, si_z, _mm512_fmadd_ps(fj, sj_z, _mm512_mul_ps(fk, sk_z)));
    const __m512 qz = _mm512_add_ps(z0, oz);
    const __m512 inv_z = _mm512_div_ps(one, qz);
    const __m512 x = _mm512_fmadd_ps(_mm512_fnmadd_ps(x0, oz, ox), inv_z, x0);
    const __m512 y = _mm512_fmadd_ps(_mm512_fnmadd_ps(y0, oz, oy), inv_z, y0);
    const __m512 r2 = _mm512_fmadd_ps(x, x, _mm512_mul_ps(y, y));
    __m512 dx, dy;
    Distort16(distortion, x, y, r2, &dx, &dy);
    const __m512 tu = _mm512_fmadd_ps(fx, dx, cx_half), tv = _mm512_fmadd_ps(fy, dy, cy_half);
    const __m512 pu = _mm512_roundscale_ps(tu, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC),
                 pv = _mm512_roundscale_ps(tv, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    const __m512 frac_u = _mm512_sub_ps(tu, pu), frac_v = _mm512_sub_ps(tv, pv);
    const __mmask16 unbounded =
        _mm512_cmp_ps_mask(qz, min_depth, _CMP_NGE_UQ) | _mm512_cmp_ps_mask(r2, max_r2, _CMP_NLE_UQ) | far_from_anchor;
    const __mmask16 low_u = _mm512_cmp_ps_mask(frac_u, margin_u, _CMP_NGE_UQ),
                    high_u = _mm512_cmp_ps_mask(frac_u, far_u, _CMP_NLE_UQ),
                    low_v = _mm512_cmp_ps_mask(frac_v, margin_v, _CMP_NGE_UQ),
                    high_v = _mm512_cmp_ps_mask(frac_v, far_v, _CMP_NLE_UQ);
    const __mmask16 unsure = unbounded | low_u | high_u | low_v | high_v;
    const __m512i u = _mm512_cvttps_epi32(pu), v = _mm512_cvttps_epi32(pv);
    const __m512i bx = _mm512_sub_epi32(u, box_x), by = _mm512_sub_epi32(v, box_y);
    const __mmask16 in_box = InRange16(bx, by, box_w, box_h);
    const __mmask16 foreground = MaskBits16(words, bx, by, in_box, tiles_per_row);
    __mmask16 unsure_lanes = unsure & live;
    __mmask16 unseen = 0;
    if (unseen_lanes != 0 && (~in_box & live) != 0) {
      unseen = ~InRange16(u, v, width, height) & unseen_lanes;
    }
    __mmask16 survivors = (foreground | unseen) & live & ~unsure_lanes;
    if (unsure_lanes != 0) {
      const __m512i bx2 = _mm512_mask_add_epi32(_mm512_mask_sub_epi32(bx, low_u, bx, one_i), high_u, bx, one_i);
      const __m512i by2 = _mm512_mask_add_epi32(_mm512_mask_sub_epi32(by, low_v, by, one_i), high_v, by, one_i);
      const __mmask16 unsure_u = low_u | high_u, unsure_v = low_v | high_v;
      const __mmask16 one_coordinate = (unsure_u ^ unsure_v) & ~((low_u & high_u) | (low_v & high_v));
      const __mmask16 candidates = one_coordinate & in_box & InRange16(bx2, by2, box_w, box_h) & ~unbounded;
      const __mmask16 foreground2 = MaskBits16(words, bx2, by2, candidates, tiles_per_row);
      const __mmask16 decided = candidates & ~(foreground ^ foreground2) & unsure_lanes;
      survivors |= foreground & decided;
      unsure_lanes &= ~decided;
      two_pixel_count += __builtin_popcount(unsigned(decided));
    }
    unsure_count += __builtin_popcount(unsigned(unsure_lanes));
    for (unsigned lanes = unsure_lanes; lanes != 0; lanes &= lanes - 1) {
      const int lane = __builtin_ctz(lanes), b = a + lane;
      if (Survives(view, g.At(g.RowStart(j[b], k[b]), i[b]), outside_image_carves)) survivors |= __mmask16(1u << lane);
    }
    _mm512_storeu_si512(i + kept, _mm512_maskz_compress_epi32(survivors, i16));
    _mm512_storeu_si512(j + kept, _mm512_maskz_compress_epi32(survivors, j16));
    _mm512_storeu_si512(k + kept, _mm512_maskz_compress_epi32(survivors, k16));
    kept += __builtin_popcount(unsigned(survivors));
  }
  counts->exact_lanes += unsure_count;
  counts->two_pixel_lanes += two_pixel_count;
  return kept;
}

__attribute__((target("avx2,fma"))) float HorizontalMin(__m256 a) {
  a = _mm256_min_ps(a, _mm256_permute2f128_ps(a, a, 1));
  a = _mm256_min_ps(a, _mm256_shuffle_ps(a, a, 0x4E));
  a = _mm256_min_ps(a, _mm256_shuffle_ps(a, a, 0xB1));
  return _mm256_cvtss_f32(a);
}

__attribute__((target("avx2,fma"))) bool ProjectedCornerBoundsAvx2(const Camera& cam, const Eigen::Vector3d& q0,
                                                                   const Eigen::Vector3d& ex, const Eigen::Vector3d& ey,
                                                                   const Eigen::Vector3d& ez, double* x0, double* y0,
                                                                   double* x1, double* y1) {
  // Lane c is the corner with ex if bit 0 of c is set, ey if bit 1, ez if bit 2.
  const __m256 m1 = _mm256_setr_ps(0, 1, 0, 1, 0, 1, 0, 1), m2 = _mm256_setr_ps(0, 0, 1, 1, 0, 0, 1, 1),
               m4 = _mm256_setr_ps(0, 0, 0, 0, 1, 1, 1, 1);
  __m256 q[3];
  for (int axis = 0; axis < 3; ++axis) {
    q[axis] = _mm256_fmadd_ps(
        m1, _mm256_set1_ps(float(ex[axis])),
        _mm256_fmadd_ps(m2, _mm256_set1_ps(float(ey[axis])),
                        _mm256_fmadd_ps(m4, _mm256_set1_ps(float(ez[axis])), _mm256_set1_ps(float(q0[axis])))));
  }
  const __m256 qx = q[0], qy = q[1], qz = q[2];
  // In front with room for the rounding of qz (a few ulps of |q0| + |e|).
  const float min_z = float(1e-6 + 1e-6 * (q0.norm() + ex.norm() + ey.norm() + ez.norm()));
  if (_mm256_movemask_ps(_mm256_cmp_ps(qz, _mm256_set1_ps(min_z), _CMP_GT_OQ)) != 0xFF) return false;
  const __m256 inv_z = _mm256_div_ps(_mm256_set1_ps(1.0f), qz);
  const __m256 x = _mm256_mul_ps(qx, inv_z), y = _mm256_mul_ps(qy, inv_z);
  const __m256 r2 = _mm256_fmadd_ps(x, x, _mm256_mul_ps(y, y));
  __m256 dx, dy;
  Distort(MakeFloatDistortion(LensFloatsOf(cam)), x, y, r2, &dx, &dy);
  const __m256 u = _mm256_fmadd_ps(_mm256_set1_ps(float(cam.fx)), dx, _mm256_set1_ps(float(cam.cx)));
  const __m256 v = _mm256_fmadd_ps(_mm256_set1_ps(float(cam.fy)), dy, _mm256_set1_ps(float(cam.cy)));
  const __m256 sign = _mm256_set1_ps(-0.0f);
  const __m256 largest = _mm256_max_ps(_mm256_andnot_ps(sign, u), _mm256_andnot_ps(sign, v));
  // Not finite, or so large that float spacing is no longer small against a pixel.
  if (_mm256_movemask_ps(_mm256_cmp_ps(largest, _mm256_set1_ps(1e7f), _CMP_LT_OQ)) != 0xFF) return false;
  // Twice an a-priori bound on the float pixel's error, u = 2^-24: each coordinate of q
  // within 4u of the summed magnitudes M (four conversions, three FMAs); x = qx / qz within
  // that (1 + r) / z plus 2u r, first order, which needs z well above the error (hence
  // z >= 1e-4 M); the distortion moves this by at most its Lipschitz constant on r <= r_max
  // (bounded as MakeSinglePrecisionFilter does) and adds its own roundings; the pixel fma
  // with the rounded focal length and centre adds 2u (f |d| + |c| + 1). 0.01 px covers the
  // double reference's rounding.
  const double ulp = std::ldexp(1.0, -24);
  const double magnitude = q0.lpNorm<Eigen::Infinity>() + ex.lpNorm<Eigen::Infinity>() + ey.lpNorm<Eigen::Infinity>() +
                           ez.lpNorm<Eigen::Infinity>();
  const double z_min = HorizontalMin(qz), r2_max = -HorizontalMin(_mm256_xor_ps(r2, sign)), r_max = std::sqrt(r2_max);
  if (!(z_min >= 1e-4 * magnitude)) return false;
  const DistortionBound bound = BoundDistortion(cam, r2_max);
  const double normalised = 4 * ulp * magnitude * (1 + r_max) / z_min + 2 * ulp * r_max;
  const double lipschitz = bound.lipschitz, distorted = bound.magnitude;
  const double evaluation = 16 * ulp * (distorted + r_max * bound.k_derivative);
  const double focal = std::max(cam.fx, cam.fy), centre = std::max(std::abs(cam.cx), std::abs(cam.cy));
  const double slack =
      2 * (focal * (lipschitz * normalised + evaluation) + 2 * ulp * (focal * distorted + centre + 1)) + 0.01;
  if (!std::isfinite(slack)) return false;
  *x0 = double(HorizontalMin(u)) - slack;
  *x1 = double(-HorizontalMin(_mm256_xor_ps(u, sign))) + slack;
  *y0 = double(HorizontalMin(v)) - slack;
  *y1 = double(-HorizontalMin(_mm256_xor_ps(v, sign))) + slack;
  return true;
}
#endif

}  // namespace

DistortionBound BoundDistortion(const Camera& c, double r2) {
  const double r = std::sqrt(r2);
  DistortionBound b;
  b.k_abs = std::abs(c.k1) * r2 + std::abs(c.k2) * r2 * r2 + std::abs(c.k3) * r2 * r2 * r2;
  b.k_derivative = std::abs(c.k1) * r2 + 2 * std::abs(c.k2) * r2 * r2 + 3 * std::abs(c.k3) * r2 * r2 * r2;
  const double tangential = std::abs(c.p1) + std::abs(c.p2);
  b.magnitude = r * (1 + b.k_abs) + 3 * tangential * r2;
  b.lipschitz = 1 + b.k_abs + 4 * b.k_derivative + 8 * tangential * r;
  return b;
}

double FloatDistortionRounding(const DistortionBound& bound, double rho) {
  const double u = std::ldexp(1.0, -24);
  return 8 * u * (bound.magnitude + rho * bound.k_derivative);
}

bool DistortAsKernel(VoxelTestKernel kernel, const Camera& camera, const float* x, const float* y, int n, float* dx,
                     float* dy) {
  if (n % 16 != 0) ThrowInternalError("DistortAsKernel: {} points are not a multiple of 16", n);
  if (kernel == VoxelTestKernel::kScalar || !VoxelTestKernelAvailable(kernel)) return false;
#ifdef PANICLE3D_HAVE_AVX2_KERNEL
  if (kernel == VoxelTestKernel::kAvx512) {
    DistortPoints16(camera, x, y, n, dx, dy);
  } else {
    DistortPoints8(camera, x, y, n, dx, dy);
  }
  return true;
#else
  (void)camera, (void)x, (void)y, (void)dx, (void)dy;
  return false;
#endif
}

bool ProjectedCornerBounds(const Camera& camera, const Eigen::Vector3d& q0, const Eigen::Vector3d& ex,
                           const Eigen::Vector3d& ey, const Eigen::Vector3d& ez, double* x0, double* y0, double* x1,
                           double* y1) {
#ifdef PANICLE3D_HAVE_AVX2_KERNEL
  if (VoxelTestKernelAvailable(VoxelTestKernel::kAvx2)) {
    return ProjectedCornerBoundsAvx2(camera, q0, ex, ey, ez, x0, y0, x1, y1);
  }
#endif
  (void)camera, (void)q0, (void)ex, (void)ey, (void)ez, (void)x0, (void)y0, (void)x1, (void)y1;
  return false;
}

GridInView::GridInView(const CarvingView& view, const VoxelGrid& grid, double margin_scale)
    : first(view.ToCamera(grid.Centre(0, 0, 0))),
      step_i(view.rotation().col(0) * grid.voxel_mm),
      step_j(view.rotation().col(1) * grid.voxel_mm),
      step_k(view.rotation().col(2) * grid.voxel_mm) {
  filter = MakeSinglePrecisionFilter(view, *this, grid, margin_scale);
}

bool VoxelTestKernelAvailable(VoxelTestKernel kernel) {
#ifdef PANICLE3D_HAVE_AVX2_KERNEL
  // (__builtin_cpu_init: this may run during static initialisation, before libgcc's own.)
  static const bool avx2 = (__builtin_cpu_init(), __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"));
  static const bool avx512 = avx2 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  switch (kernel) {
    case VoxelTestKernel::kScalar: return true;
    case VoxelTestKernel::kAvx2: return avx2;
    case VoxelTestKernel::kAvx512: return avx512;
  }
  return false;
#else
  return kernel == VoxelTestKernel::kScalar;
#endif
}

VoxelTestKernel FastestVoxelTestKernel() {
  if (VoxelTestKernelAvailable(VoxelTestKernel::kAvx512)) return VoxelTestKernel::kAvx512;
  if (VoxelTestKernelAvailable(VoxelTestKernel::kAvx2)) return VoxelTestKernel::kAvx2;
  return VoxelTestKernel::kScalar;
}

const char* VoxelTestKernelName(VoxelTestKernel kernel) {
  switch (kernel) {
    case VoxelTestKernel::kScalar: return "scalar";
    case VoxelTestKernel::kAvx2: return "AVX2+FMA, 8 lanes";
    case VoxelTestKernel::kAvx512: return "AVX-512, 16 lanes";
  }
  return "?";
}

int KeepSurvivors(const CarvingView& view, const GridInView& in_view, bool outside_image_carves, VoxelTestKernel kernel,
                  std::int32_t* i, std::int32_t* j, std::int32_t* k, int n, VoxelTestStats* stats, bool near_first) {
  VoxelTestStats counts;
  int kept = -1;
#ifndef NDEBUG
  for (int a = 0; near_first && a < n; ++a) {
    assert(std::abs(i[a] - i[0]) <= in_view.filter.max_offset && std::abs(j[a] - j[0]) <= in_view.filter.max_offset &&
           std::abs(k[a] - k[0]) <= in_view.filter.max_offset);
  }
#endif
#ifdef PANICLE3D_HAVE_AVX2_KERNEL
  if (n > 0 && in_view.filter.usable && kernel != VoxelTestKernel::kScalar && VoxelTestKernelAvailable(kernel)) {
    const auto run = [&](auto filtered) { return filtered(view, in_view, outside_image_carves, i, j, k, n, &counts); };
    if (kernel == VoxelTestKernel::kAvx512) {
      kept = near_first ? run(KeepSurvivorsFiltered16<true>) : run(KeepSurvivorsFiltered16<false>);
    } else {
      kept = near_first ? run(KeepSurvivorsFiltered<true>) : run(KeepSurvivorsFiltered<false>);
    }
  }
#endif
  (void)kernel, (void)near_first;
  if (kept < 0) {
    kept = KeepSurvivorsScalar(view, in_view, outside_image_carves, i, j, k, n);
    counts.exact_lanes = n;
  }
  if (stats) {
    stats->lanes += n;
    stats->exact_lanes += counts.exact_lanes;
    stats->two_pixel_lanes += counts.two_pixel_lanes;
    stats->avx2_lanes += counts.avx2_lanes;
    stats->avx512_lanes += counts.avx512_lanes;
  }
  return kept;
}

}  // namespace panicle3d::carving
