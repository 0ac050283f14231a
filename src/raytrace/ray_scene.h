// The only place that talks to Embree: one Embree scene of every face's
// triangles, with occlusion (segment) and closest-hit queries.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::raytrace {

struct Hit {
  bool found = false;
  int face = -1;
  double t = 0;  // distance along the (unit) direction
  Vec3 point;
};

// Segments with the faces their end points lie on. Filled on the calling
// thread while set by set_thread_segment_log (the benchmark uses it to time
// bare Embree on the very rays a transport run traced).
struct SegmentLog {
  std::vector<Vec3> a, b;
  std::vector<int> face_a, face_b;
};
void set_thread_segment_log(SegmentLog* log);

class RayScene {
 public:
  explicit RayScene(const scene::Scene& scene);
  ~RayScene();
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  // True if something blocks the open segment from a to b. The end points
  // lie on faces `face_a` and `face_b` (-1: none), which are ignored: a planar
  // face cannot block a segment leaving its own plane, and ignoring them
  // avoids false hits from float rounding at the end points. The first and
  // last `epsilon` (relative to the scene size) of the segment are not tested
  // either, for neighbours that touch an end point.
  bool occluded(const Vec3& a, const Vec3& b, int face_a = -1, int face_b = -1) const;

  // Occlusion of the segments from a (on face_a) to each b[k] (on
  // face_b[k]), k < count: blocked[k] = 1 where occluded(a, b[k], face_a,
  // face_b[k]) is true. Traced as Embree packets of eight rays, which share
  // their origin: the same rays, at about half the cost per ray
  // (docs/PERFORMANCE.md, "Rays in packets").
  void occluded_from(const Vec3& a, int face_a, const Vec3* b, const int* face_b,
                     std::size_t count, std::uint8_t* blocked) const;

  // Occlusion of many segments at once; result[k] = 1 if segment k is blocked.
  void occluded(const SegmentLog& segments, std::vector<std::uint8_t>& result) const;

  // Closest hit along a ray (direction need not be unit).
  Hit intersect(const Vec3& origin, const Vec3& direction, double t_max = INFINITY) const;

  double epsilon() const { return eps; }
  // The epsilon a RayScene of this scene uses: 1e-6 of the scene's size.
  static double epsilon_for(const scene::Scene& scene);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl;
  double eps;
};


// Sets flush-to-zero and denormals-are-zero for the calling thread (Embree's
// advice for every thread that traces rays).
void set_ray_thread_flags();

}  // namespace penumbra::raytrace
