#include "panicle3d/simulation/renderer.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "panicle3d/core/error.h"
#include "panicle3d/simulation/random.h"

namespace panicle3d::simulation {
namespace {

struct Sample {
  std::array<float, 3> rgb;
  SurfaceLabel label = SurfaceLabel::kBackground;
  std::uint64_t key = 0;  // which object (and board square) the sample sees; 0 = nothing
};

class ViewSampler {
 public:
  ViewSampler(const std::vector<Primitive>& primitives, const Bvh& bvh, const Rig& rig, double theta_deg,
              const RenderOptions& options)
      : primitives_(primitives), bvh_(bvh), camera_(rig.camera), options_(options) {
    const Eigen::Isometry3d camera_from_plant = rig.CameraFromPlant(theta_deg);
    plant_from_camera_ = camera_from_plant.linear().transpose();
    origin_ = camera_from_plant.inverse().translation();
    light_ = (plant_from_camera_ * options.light_direction_camera).normalized();
  }

  Sample At(double u, double v) const {
    Ray ray{origin_, (plant_from_camera_ * camera_.Unproject({u, v})).normalized()};
    Hit hit;
    std::uint32_t index = 0;
    Sample sample;
    if (!bvh_.ClosestHit(ray, 1e9, &hit, &index)) {
      // A faint vertical gradient, as a lit booth wall has.
      const float shade = float(1.15 - 0.3 * v / camera_.height);
      for (int k = 0; k < 3; ++k) sample.rgb[k] = options_.background_rgb[k] * shade;
      return sample;
    }
    const Primitive& p = primitives_[index];
    std::array<float, 3> base = hit.top_cap ? p.top_rgb : p.rgb;
    sample.key = (std::uint64_t(p.object_id) << 1) | 1;
    if (p.type == PrimitiveType::kBoard) {
      const int iu = int(std::floor(hit.board_uv.x() / p.square_mm));
      const int iv = int(std::floor(hit.board_uv.y() / p.square_mm));
      const bool margin = hit.board_uv.x() < -p.square_mm || hit.board_uv.y() < -p.square_mm ||
                          hit.board_uv.x() >= p.radii.y() - p.square_mm || hit.board_uv.y() >= p.radius - p.square_mm;
      float value = 0.42f;  // unprinted back
      if (hit.board_front) value = margin || ((iu + iv) & 1) ? 0.88f : 0.05f;
      base = {value, value, value};
      sample.key = (sample.key << 12) ^ (std::uint64_t(iu + 64) << 6) ^ std::uint64_t(iv + 32) ^
                   (hit.board_front ? 0x800000u : 0u);
    }
    Eigen::Vector3d n = hit.normal;
    if (n.dot(ray.direction) > 0) n = -n;  // thin blades are lit on the side we see
    const double light = options_.ambient + options_.diffuse * std::max(0.0, n.dot(light_));
    for (int k = 0; k < 3; ++k) sample.rgb[k] = float(std::min(1.0, base[k] * light));
    sample.label = p.label;
    return sample;
  }

 private:
  const std::vector<Primitive>& primitives_;
  const Bvh& bvh_;
  const Camera& camera_;
  const RenderOptions& options_;
  Eigen::Matrix3d plant_from_camera_;
  Eigen::Vector3d origin_;
  Eigen::Vector3d light_;
};

// Unit-variance noise as the sum of four uniforms (Irwin-Hall): close enough to Gaussian
// for sensor noise and without the log/cos of Box-Muller, costly per pixel and channel.
double SensorNoise(std::uint64_t seed, std::uint64_t view, std::uint64_t pixel, std::uint64_t channel) {
  double sum = 0;
  for (std::uint64_t k = 0; k < 4; ++k) sum += HashUniform(seed, view, pixel, 4 * channel + k);
  return (sum - 2.0) * std::sqrt(3.0);
}

}  // namespace

RenderedView RenderView(const std::vector<Primitive>& primitives, const Bvh& bvh, const Rig& rig, double theta_deg,
                        const RenderOptions& options, std::uint64_t view_index) {
  const int width = rig.camera.width, height = rig.camera.height;
  RenderedView out;
  out.image_bgr.create(height, width, CV_8UC3);
  out.silhouette.create(height, width, CV_8UC1);
  out.panicle.create(height, width, CV_8UC1);
  const ViewSampler sampler(primitives, bvh, rig, theta_deg, options);
  const int band_rows = 32;
  const int bands = (height + band_rows - 1) / band_rows;

  tbb::parallel_for(tbb::blocked_range<int>(0, bands), [&](const tbb::blocked_range<int>& range) {
    std::vector<Sample> centres;
    for (int band = range.begin(); band != range.end(); ++band) {
      const int row_begin = band * band_rows, row_end = std::min(height, row_begin + band_rows);
      // Centre samples for the band plus a one-row halo, to detect edges at band borders.
      const int halo_begin = std::max(0, row_begin - 1), halo_end = std::min(height, row_end + 1);
      centres.resize(std::size_t(halo_end - halo_begin) * width);
      for (int y = halo_begin; y < halo_end; ++y) {
        for (int x = 0; x < width; ++x) centres[std::size_t(y - halo_begin) * width + x] = sampler.At(x, y);
      }
      auto centre = [&](int x, int y) -> const Sample& { return centres[std::size_t(y - halo_begin) * width + x]; };
      const int s = options.supersampling;
      for (int y = row_begin; y < row_end; ++y) {
        auto* bgr = out.image_bgr.ptr<cv::Vec3b>(y);
        auto* silhouette = out.silhouette.ptr<std::uint8_t>(y);
        auto* panicle = out.panicle.ptr<std::uint8_t>(y);
        for (int x = 0; x < width; ++x) {
          const Sample& c = centre(x, y);
          bool edge = false;
          for (int dy = -1; dy <= 1 && !edge; ++dy) {
            const int yy = y + dy;
            if (yy < halo_begin || yy >= halo_end) continue;
            for (int dx = -1; dx <= 1; ++dx) {
              const int xx = x + dx;
              if (xx >= 0 && xx < width && centre(xx, yy).key != c.key) {
                edge = true;
                break;
              }
            }
          }
          double rgb[3] = {0, 0, 0};
          int plant = 0, panicle_count = 0, count = 0;
          auto accumulate = [&](const Sample& sample) {
            for (int k = 0; k < 3; ++k) rgb[k] += sample.rgb[k];
            plant += sample.label != SurfaceLabel::kBackground;
            panicle_count += sample.label == SurfaceLabel::kPanicle;
            ++count;
          };
          if (edge && s > 1) {
            for (int sy = 0; sy < s; ++sy) {
              for (int sx = 0; sx < s; ++sx) {
                accumulate(sampler.At(x + (sx + 0.5) / s - 0.5, y + (sy + 0.5) / s - 0.5));
              }
            }
          } else {
            accumulate(c);
          }
          const std::uint64_t pixel = std::uint64_t(y) * width + x;
          for (int k = 0; k < 3; ++k) {
            const double noise = options.noise_sigma > 0
                                     ? options.noise_sigma * SensorNoise(options.noise_seed, view_index, pixel, k)
                                     : 0.0;
            const double value = 255.0 * rgb[k] / count + noise;
            bgr[x][2 - k] = std::uint8_t(std::clamp(std::lround(value), 0L, 255L));
          }
          silhouette[x] = plant > 0 ? 255 : 0;
          panicle[x] = panicle_count > 0 && 2 * panicle_count >= plant ? 255 : 0;
        }
      }
    }
  });
  return out;
}

int CastPixelRay(const Bvh& bvh, const Rig& rig, double theta_deg, const Eigen::Vector2d& pixel, Hit* hit) {
  const Eigen::Isometry3d camera_from_plant = rig.CameraFromPlant(theta_deg);
  Ray ray{camera_from_plant.inverse().translation(),
          (camera_from_plant.linear().transpose() * rig.camera.Unproject(pixel)).normalized()};
  std::uint32_t index = 0;
  return bvh.ClosestHit(ray, 1e9, hit, &index) ? int(index) : -1;
}

}  // namespace panicle3d::simulation
