#pragma once
// A seeded generator with distributions written out here, because the standard
// library's distributions differ between implementations and the simulator's output
// must be the same bytes for the same seed everywhere.
#include <cmath>
#include <cstdint>

namespace panicle3d::simulation {

class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed ^ 0x9E3779B97F4A7C15ull) { Next(); }

  // splitmix64: tiny, fast, and good enough for procedural geometry.
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double Uniform() { return double(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  int UniformInt(int lo, int hi) { return lo + int(Next() % std::uint64_t(hi - lo + 1)); }  // inclusive
  bool Bernoulli(double p) { return Uniform() < p; }
  double Normal(double mean, double sigma) {
    const double u1 = 1.0 - Uniform(), u2 = Uniform();
    return mean + sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  std::uint64_t state_;
};

// Stateless hash of up to four integers to a uniform in [0, 1): per-pixel sensor noise
// that does not depend on the order threads render pixels in.
inline double HashUniform(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d) {
  std::uint64_t z = a * 0x9E3779B97F4A7C15ull ^ (b + 0x632BE59BD9B4E019ull) * 0xBF58476D1CE4E5B9ull ^
                    (c + 0x8CB92BA72F3D8DD7ull) * 0x94D049BB133111EBull ^ (d + 0x2545F4914F6CDD1Dull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return double(z >> 11) * 0x1.0p-53;
}

}  // namespace panicle3d::simulation
