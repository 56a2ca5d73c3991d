#include "panicle3d/carving/voxel_test.h"

#include <algorithm>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define PANICLE3D_HAVE_AVX2_KERNEL 1
#endif

namespace panicle3d::carving {
namespace {

int KeepSurvivorsScalar(const CarvingView& view, const GridInView& in_view, bool outside_image_carves,
                        std::int32_t* i, std::int32_t* j, std::int32_t* k, int n) {
  int kept = 0;
  for (int a = 0; a < n; ++a) {
    const bool survives = Survives(view, in_view.At(in_view.RowStart(j[a], k[a]), i[a]), outside_image_carves);
    i[kept] = i[a];
    j[kept] = j[a];
    k[kept] = k[a];
    kept += survives;
  }
  return kept;
}

#ifdef PANICLE3D_HAVE_AVX2_KERNEL
// Survives for four voxels: every line below is one step of GridInView, Camera::Project,
// Camera::Distort, PixelOfCameraPoint, InImage or IsForeground, as mul and add (never FMA)
// in their order, so each lane rounds exactly as the scalar code does.
__attribute__((target("avx2"))) int KeepSurvivorsAvx2(const CarvingView& view, const GridInView& g,
                                                      bool outside_image_carves, std::int32_t* i, std::int32_t* j,
                                                      std::int32_t* k, int n) {
  const Camera& cam = view.camera();
  const __m256d fx = _mm256_set1_pd(cam.fx), fy = _mm256_set1_pd(cam.fy), cx = _mm256_set1_pd(cam.cx),
                cy = _mm256_set1_pd(cam.cy);
  const __m256d k1 = _mm256_set1_pd(cam.k1), k2 = _mm256_set1_pd(cam.k2), k3 = _mm256_set1_pd(cam.k3);
  const __m256d p1 = _mm256_set1_pd(cam.p1), p2 = _mm256_set1_pd(cam.p2);
  const __m256d two_p1 = _mm256_set1_pd(2 * cam.p1), two_p2 = _mm256_set1_pd(2 * cam.p2);
  const __m256d one = _mm256_set1_pd(1.0), two = _mm256_set1_pd(2.0), half = _mm256_set1_pd(0.5),
                zero = _mm256_setzero_pd();
  const __m256d clamp_lo = _mm256_set1_pd(-1e9), clamp_hi = _mm256_set1_pd(1e9);
  const __m256d first_x = _mm256_set1_pd(g.first.x()), first_y = _mm256_set1_pd(g.first.y()),
                first_z = _mm256_set1_pd(g.first.z());
  const __m256d sk_x = _mm256_set1_pd(g.step_k.x()), sk_y = _mm256_set1_pd(g.step_k.y()),
                sk_z = _mm256_set1_pd(g.step_k.z());
  const __m256d sj_x = _mm256_set1_pd(g.step_j.x()), sj_y = _mm256_set1_pd(g.step_j.y()),
                sj_z = _mm256_set1_pd(g.step_j.z());
  const __m256d si_x = _mm256_set1_pd(g.step_i.x()), si_y = _mm256_set1_pd(g.step_i.y()),
                si_z = _mm256_set1_pd(g.step_i.z());
  const cv::Rect& box = view.box();
  const __m128i box_x = _mm_set1_epi32(box.x), box_y = _mm_set1_epi32(box.y), box_w = _mm_set1_epi32(box.width),
                box_h = _mm_set1_epi32(box.height);
  const __m128i width = _mm_set1_epi32(cam.width), height = _mm_set1_epi32(cam.height),
                minus_one = _mm_set1_epi32(-1), seven = _mm_set1_epi32(7),
                tiles_per_row = _mm_set1_epi32(view.tiles_per_row());
  const std::uint64_t* tiles = view.tiles();
  const int unseen_survives = outside_image_carves ? 0 : 1;
  int kept = 0;
  for (int a = 0; a < n; a += 4) {
    const __m256d id = _mm256_cvtepi32_pd(_mm_loadu_si128(reinterpret_cast<const __m128i*>(i + a)));
    const __m256d jd = _mm256_cvtepi32_pd(_mm_loadu_si128(reinterpret_cast<const __m128i*>(j + a)));
    const __m256d kd = _mm256_cvtepi32_pd(_mm_loadu_si128(reinterpret_cast<const __m128i*>(k + a)));
    __m256d qx = _mm256_add_pd(first_x, _mm256_mul_pd(sk_x, kd));
    __m256d qy = _mm256_add_pd(first_y, _mm256_mul_pd(sk_y, kd));
    __m256d qz = _mm256_add_pd(first_z, _mm256_mul_pd(sk_z, kd));
    qx = _mm256_add_pd(qx, _mm256_mul_pd(sj_x, jd));
    qy = _mm256_add_pd(qy, _mm256_mul_pd(sj_y, jd));
    qz = _mm256_add_pd(qz, _mm256_mul_pd(sj_z, jd));
    qx = _mm256_add_pd(qx, _mm256_mul_pd(si_x, id));
    qy = _mm256_add_pd(qy, _mm256_mul_pd(si_y, id));
    qz = _mm256_add_pd(qz, _mm256_mul_pd(si_z, id));
    const __m256d in_front = _mm256_cmp_pd(qz, zero, _CMP_GT_OQ);
    const __m256d z = _mm256_blendv_pd(one, qz, in_front);  // lanes behind are ignored; keep them finite
    const __m256d x = _mm256_div_pd(qx, z), y = _mm256_div_pd(qy, z);
    const __m256d r2 = _mm256_add_pd(_mm256_mul_pd(x, x), _mm256_mul_pd(y, y));
    const __m256d radial = _mm256_add_pd(
        one, _mm256_mul_pd(r2, _mm256_add_pd(k1, _mm256_mul_pd(r2, _mm256_add_pd(k2, _mm256_mul_pd(r2, k3))))));
    // x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    const __m256d dx =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(x, radial), _mm256_mul_pd(_mm256_mul_pd(two_p1, x), y)),
                      _mm256_mul_pd(p2, _mm256_add_pd(r2, _mm256_mul_pd(_mm256_mul_pd(two, x), x))));
    // y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    const __m256d dy = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(y, radial),
                      _mm256_mul_pd(p1, _mm256_add_pd(r2, _mm256_mul_pd(_mm256_mul_pd(two, y), y)))),
        _mm256_mul_pd(_mm256_mul_pd(two_p2, x), y));
    __m256d pu = _mm256_add_pd(_mm256_mul_pd(fx, dx), cx), pv = _mm256_add_pd(_mm256_mul_pd(fy, dy), cy);
    pu = _mm256_min_pd(_mm256_max_pd(_mm256_floor_pd(_mm256_add_pd(pu, half)), clamp_lo), clamp_hi);
    pv = _mm256_min_pd(_mm256_max_pd(_mm256_floor_pd(_mm256_add_pd(pv, half)), clamp_lo), clamp_hi);
    const __m128i u = _mm256_cvttpd_epi32(pu), v = _mm256_cvttpd_epi32(pv);
    const __m128i in_image =
        _mm_and_si128(_mm_and_si128(_mm_cmpgt_epi32(u, minus_one), _mm_cmpgt_epi32(v, minus_one)),
                      _mm_and_si128(_mm_cmplt_epi32(u, width), _mm_cmplt_epi32(v, height)));
    // 64-bit all-ones lanes of in_front, packed to 32 bits.
    const __m128i front32 = _mm256_cvtpd_epi32(_mm256_and_pd(in_front, one));
    const __m128i seen = _mm_and_si128(in_image, _mm_cmpeq_epi32(front32, _mm_set1_epi32(1)));
    const __m128i bx = _mm_sub_epi32(u, box_x), by = _mm_sub_epi32(v, box_y);
    const __m128i in_box = _mm_and_si128(_mm_and_si128(_mm_cmpgt_epi32(bx, minus_one), _mm_cmpgt_epi32(by, minus_one)),
                                         _mm_and_si128(_mm_cmplt_epi32(bx, box_w), _mm_cmplt_epi32(by, box_h)));
    const __m128i readable = _mm_and_si128(in_box, seen);
    const __m128i tile = _mm_and_si128(
        readable, _mm_add_epi32(_mm_mullo_epi32(_mm_srli_epi32(by, 3), tiles_per_row), _mm_srli_epi32(bx, 3)));
    const __m128i bit = _mm_or_si128(_mm_slli_epi32(_mm_and_si128(by, seven), 3), _mm_and_si128(bx, seven));
    alignas(16) std::int32_t tile_of[4], bit_of[4], readable_of[4], seen_of[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(tile_of), tile);
    _mm_store_si128(reinterpret_cast<__m128i*>(bit_of), bit);
    _mm_store_si128(reinterpret_cast<__m128i*>(readable_of), readable);
    _mm_store_si128(reinterpret_cast<__m128i*>(seen_of), seen);
    // Scalar tile reads: measured faster here than an AVX2 gather.
    const int lanes = std::min(4, n - a);
    for (int l = 0; l < lanes; ++l) {
      const int foreground = readable_of[l] ? int((tiles[tile_of[l]] >> bit_of[l]) & 1u) : 0;
      const int survives = seen_of[l] ? foreground : unseen_survives;
      i[kept] = i[a + l];
      j[kept] = j[a + l];
      k[kept] = k[a + l];
      kept += survives;
    }
  }
  return kept;
}
#endif

}  // namespace

bool CpuHasAvx2() {
#ifdef PANICLE3D_HAVE_AVX2_KERNEL
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
#else
  return false;
#endif
}

int KeepSurvivors(const CarvingView& view, const GridInView& in_view, bool outside_image_carves, bool simd,
                  std::int32_t* i, std::int32_t* j, std::int32_t* k, int n) {
#ifdef PANICLE3D_HAVE_AVX2_KERNEL
  if (simd && CpuHasAvx2()) return KeepSurvivorsAvx2(view, in_view, outside_image_carves, i, j, k, n);
#endif
  (void)simd;
  return KeepSurvivorsScalar(view, in_view, outside_image_carves, i, j, k, n);
}

}  // namespace panicle3d::carving
