// Probing a solution at given surface points (docs/usage.md, probe): POINTS.csv has a
// header `x,y,z,nx,ny,nz`; the answer has `x,y,z,face,B_r,B_g,B_b,H_r,H_g,H_b`.
// A point lies on a face if it is within 1e-6 m of the face's plane, inside
// the polygon (within 1e-9 of the scene size) and the given normal agrees with
// the face's (cosine above 0.5). A point on no face is an error row: face -1
// and nan values, and a warning naming its line.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "raytrace/ray_scene.h"
#include "scene/scene.h"
#include "pipeline/solution.h"

namespace penumbra::output {

struct ProbePoint {
  Vec3 position, normal;
  int line = 0;
};

struct ProbeResult {
  ProbePoint point;
  int face = -1;
  Rgb radiosity, irradiance;
};

// Throws InputError naming the file and line for a malformed CSV.
std::vector<ProbePoint> read_probe_points(const std::filesystem::path& path);

// The face a point lies on, or -1.
int find_face(const scene::Scene& scene, const Vec3& p, const Vec3& n);

// H gathered at a point from a solution, as `probe` does: the direct light
// (the run's direct mode) plus, unless the run was direct only,
// sum_j F(x, j) R_j over all elements with ray-traced visibility (for linear
// and quadratic elements the kernel moments of each element times its DOF
// values). The point may lie on a face (whose own elements are skipped) or
// anywhere in space (face -1: a sensor, as `grid` places on a work plane).
class IrradianceGather {
 public:
  IrradianceGather(const scene::Scene& scene, const pipeline::Solution& solution);
  ~IrradianceGather();
  // H at x with unit normal n; `row` seeds the point's shadow rays, so the
  // answer does not depend on the thread that computes it.
  Rgb irradiance(const Vec3& x, const Vec3& n, int face, std::uint64_t row) const;
  const raytrace::RayScene& rays() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl;
};

// B from the solution's basis at the point; H gathered at the point itself
// (IrradianceGather).
std::vector<ProbeResult> probe(const scene::Scene& scene, const pipeline::Solution& solution,
                               const std::vector<ProbePoint>& points);

// Exact direct light at the points (penumbra reference): H by back-projection,
// B = E + rho H.
std::vector<ProbeResult> reference(const scene::Scene& scene,
                                   const std::vector<ProbePoint>& points);

// `photometric` adds the columns illuminance_lux (of H) and luminance_cd_m2
// (of B), output/photometric.h.
void write_probe_csv(const std::filesystem::path& path, const std::vector<ProbeResult>& rows,
                     bool photometric = false);
std::string probe_csv(const std::vector<ProbeResult>& rows, bool photometric = false);

}  // namespace penumbra::output
