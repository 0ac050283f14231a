#include "geometry/sampling.h"

namespace penumbra {

void stratified_triangle_samples(const Vec3& a, const Vec3& b, const Vec3& c, int n, Rng& rng,
                                 std::vector<Vec3>& out) {
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double u = (i + rng.uniform()) / n, v = (j + rng.uniform()) / n;
      out.push_back(square_to_triangle(u, v, a, b, c));
    }
}

}  // namespace penumbra
