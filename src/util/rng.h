// Deterministic random numbers: a 64-bit Mersenne Twister seeded per task
// (per matrix row, per pixel), with the double conversion done here rather than
// by std::uniform_real_distribution, whose output is not specified across
// standard libraries.
#pragma once

#include <cstdint>
#include <random>

namespace penumbra {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine(mix(seed)) {}
  // Uniform in [0, 1).
  double uniform() { return double(engine() >> 11) * 0x1.0p-53; }

  static std::uint64_t mix(std::uint64_t x) {  // splitmix64 finaliser
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }

 private:
  std::mt19937_64 engine;
};

}  // namespace penumbra
