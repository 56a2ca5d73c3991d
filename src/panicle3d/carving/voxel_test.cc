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
// For each 4-bit survivor mask, the byte shuffle moving the surviving 32-bit lanes to the
// front in order.
struct CompactTable {
  alignas(16) std::uint8_t rows[16][16];
  CompactTable() {
    for (int mask = 0; mask < 16; ++mask) {
      int out = 0;
      for (int lane = 0; lane < 4; ++lane) {
        if (!((mask >> lane) & 1)) continue;
        for (int b = 0; b < 4; ++b) rows[mask][4 * out + b] = std::uint8_t(4 * lane + b);
        ++out;
      }
      for (; out < 4; ++out)
        for (int b = 0; b < 4; ++b) rows[mask][4 * out + b] = 0x80;  // zero
    }
  }
};
const CompactTable kCompactTable;
const auto& kCompact = kCompactTable.rows;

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
  static const std::uint64_t kNoTiles = 0;
  const std::uint64_t* tiles = view.box().empty() ? &kNoTiles : view.tiles();
  const int unseen_lanes = outside_image_carves ? 0 : 0xF;
  int kept = 0;
  for (int a = 0; a < n; a += 4) {
    const __m128i i4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(i + a));
    const __m128i j4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(j + a));
    const __m128i k4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(k + a));
    const __m256d id = _mm256_cvtepi32_pd(i4), jd = _mm256_cvtepi32_pd(j4), kd = _mm256_cvtepi32_pd(k4);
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
    const int seen_lanes = _mm_movemask_ps(_mm_castsi128_ps(seen));
    const int readable_lanes = _mm_movemask_ps(_mm_castsi128_ps(readable));
    // Scalar tile reads (measured faster here than an AVX2 gather); unreadable lanes read
    // word 0 of a non-empty view or the zero word of an empty one, and are masked off.
    const std::uint64_t w0 = tiles[_mm_extract_epi32(tile, 0)], w1 = tiles[_mm_extract_epi32(tile, 1)],
                        w2 = tiles[_mm_extract_epi32(tile, 2)], w3 = tiles[_mm_extract_epi32(tile, 3)];
    const int foreground_lanes = int((w0 >> _mm_extract_epi32(bit, 0)) & 1u) |
                                 int((w1 >> _mm_extract_epi32(bit, 1)) & 1u) << 1 |
                                 int((w2 >> _mm_extract_epi32(bit, 2)) & 1u) << 2 |
                                 int((w3 >> _mm_extract_epi32(bit, 3)) & 1u) << 3;
    const int live_lanes = n - a >= 4 ? 0xF : (1 << (n - a)) - 1;
    const int survivors = ((foreground_lanes & readable_lanes) | (~seen_lanes & unseen_lanes)) & live_lanes;
    // Compact the survivors' coordinates in registers; the 16-byte stores end at most at
    // lane a + 3, inside what this step has read.
    const __m128i order = _mm_load_si128(reinterpret_cast<const __m128i*>(kCompact[survivors]));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(i + kept), _mm_shuffle_epi8(i4, order));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(j + kept), _mm_shuffle_epi8(j4, order));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(k + kept), _mm_shuffle_epi8(k4, order));
    kept += __builtin_popcount(unsigned(survivors));
  }
  return kept;
}
#endif

}  // namespace

bool SimdVoxelTestAvailable() {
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
  if (simd && SimdVoxelTestAvailable()) return KeepSurvivorsAvx2(view, in_view, outside_image_carves, i, j, k, n);
#endif
  (void)simd;
  return KeepSurvivorsScalar(view, in_view, outside_image_carves, i, j, k, n);
}

}  // namespace panicle3d::carving
