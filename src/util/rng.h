// Deterministic random numbers, seeded per task (per matrix row, per pixel):
// Steele, Lea and Flood's SplitMix64 ("Fast splittable pseudorandom number
// generators", OOPSLA 2014), which passes BigCrush, has one word of state
// and costs a few multiplications per number: the visibility loop draws two
// per shadow ray, where std::mt19937_64's block refills showed in the
// transport's profile (docs/PERFORMANCE.md, "Transport stage (Cornell
// box)"). The double conversion is done here, not by
// std::uniform_real_distribution, whose output the standard leaves open.
#pragma once

#include <cstdint>

namespace penumbra {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state(mix(seed)) {}
  std::uint64_t next() {
    state += 0x9e3779b97f4a7c15ULL;
    std::uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }

  static std::uint64_t mix(std::uint64_t x) {  // splitmix64 finaliser
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }

 private:
  std::uint64_t state;
};

}  // namespace penumbra
