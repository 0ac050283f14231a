// The search for the occluders between a point and an emitter
// (exact_direct_internal.h): the culling cone's sides seen from the point,
// the BVH's node tests (the whole-face tests of ExactDirect::factor for a
// box), and the one walk for a batch of points (walk_for_all).
#include <vector>

#include "transport/exact_direct_internal.h"

namespace penumbra::transport {
namespace backprojection {

void cone_sides(const EmitterData& ed, const Vec3& x, std::vector<Vec3>& side) {
  const std::size_t nb = ed.cone_base.size();
  side.resize(nb);
  Vec3 centre;
  for (const Vec3& p : ed.cone_base) centre += p / double(nb);
  for (std::size_t i = 0; i < nb; ++i) {
    Vec3 m = cross(ed.cone_base[i] - x, ed.cone_base[(i + 1) % nb] - x);
    side[i] = dot(centre - x, m) < 0 ? -m : m;
  }
}

void node_tests(const Frame& ef, const EmitterData& ed, const Vec3& x, const Vec3& n, double extent,
                const std::vector<Vec3>& side, std::vector<HalfSpace>& out) {
  const double r = std::max(extent, max_abs_coordinate(x));
  out.clear();
  out.push_back(half_space(ef.n, ef.height(x), r));  // reaches in front of the emitter's plane
  out.push_back(half_space(-ef.n, 0, r));            // below x's level
  out.push_back(half_space(n, 0, r));                // in front of x
  for (const int c : ed.clip_sides) out.push_back(half_space(side[std::size_t(c)], 0, r));
}

}  // namespace backprojection

using namespace backprojection;

// A node that the search from one point k of the batch keeps overlaps k's
// pyramid, so the union of the pyramids' bounds, and reaches each of k's
// half-spaces; so it passes here (test by test, point k among those tried).
// Every face k's own search would give project_face is in the list, in
// another order; project_face then applies k's own whole-face tests, and
// the shadows are sorted into face order after it: the same shadows, and
// the same umbrae (any piece that covers the emitter answers 0; the order
// only decides which is met first, and which face the hider cache keeps).
void ExactDirect::walk_for_all(SharedWalk& w) const {
  const EmitterData& ed = impl->emitters[std::size_t(w.emitter)];
  const Frame& ef = scene.faces[std::size_t(w.emitter)].frame;
  Bounds3 pyramid = ed.bounds;
  w.tests.clear();
  std::size_t per = 0;
  for (std::size_t k = 0; k < w.count; ++k) {
    pyramid.extend(w.x[k]);
    cone_sides(ed, w.x[k], w.side);
    node_tests(ef, ed, w.x[k], w.n, impl->scene_extent, w.side, w.one);
    per = w.one.size();
    w.tests.insert(w.tests.end(), w.one.begin(), w.one.end());
  }
  auto keep = [&](const Bounds3& b) {
    if (!b.overlaps(pyramid)) return false;
    for (std::size_t j = 0; j < per; ++j) {
      bool reaches = false;
      for (std::size_t k = 0; k < w.count && !reaches; ++k)
        reaches = box_reaches(b, w.x[k], w.tests[k * per + j]);
      if (!reaches) return false;
    }
    return true;
  };
  w.faces.clear();
  impl->tree->search(
      w.x[w.count / 2], keep,
      [&](int f) {
        w.faces.push_back(f);
        return false;
      },
      nullptr);
  w.walked = true;
}

}  // namespace penumbra::transport
