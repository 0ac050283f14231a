#include "output/probe.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "basis/mean_correction.h"
#include "geometry/lambert.h"
#include "output/field.h"
#include "output/photometric.h"
#include "transport/exact_direct.h"
#include "transport/hierarchical.h"
#include "transport/higher_order_transport.h"
#include "transport/transport.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace penumbra::output {

std::vector<ProbePoint> read_probe_points(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "cannot open points file");
  std::vector<ProbePoint> pts;
  std::string line;
  int number = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (!header) {
      std::string h;
      for (char c : line)
        if (c != ' ' && c != '\t') h += c;
      if (h != "x,y,z,nx,ny,nz")
        throw InputError(path.string() + ":" + std::to_string(number),
                         "expected the header x,y,z,nx,ny,nz");
      header = true;
      continue;
    }
    std::stringstream ss(line);
    std::string cell;
    double v[6];
    int k = 0;
    while (std::getline(ss, cell, ',')) {
      if (k >= 6) {
        k = 7;
        break;
      }
      char* end = nullptr;
      v[k] = std::strtod(cell.c_str(), &end);
      while (end && (*end == ' ' || *end == '\t')) ++end;
      if (end == cell.c_str() || (end && *end != '\0'))
        throw InputError(path.string() + ":" + std::to_string(number),
                         "'" + cell + "' is not a number");
      if (!std::isfinite(v[k]))
        throw InputError(path.string() + ":" + std::to_string(number),
                         "non-finite number '" + cell + "'");
      ++k;
    }
    if (k != 6)
      throw InputError(path.string() + ":" + std::to_string(number),
                       "expected 6 comma-separated numbers x,y,z,nx,ny,nz");
    ProbePoint p;
    p.position = {v[0], v[1], v[2]};
    p.normal = {v[3], v[4], v[5]};
    // Scaled by its largest component first: a normal of 1e-200 or 1e200
    // (finite, checked above) would under- or overflow its squared length.
    const double largest = std::max({std::abs(p.normal.x), std::abs(p.normal.y), std::abs(p.normal.z)});
    if (largest == 0)
      throw InputError(path.string() + ":" + std::to_string(number), "zero-length normal");
    p.normal = normalize(p.normal / largest);
    p.line = number;
    pts.push_back(p);
  }
  if (!header) throw InputError(path.string(), "empty points file (no header)");
  return pts;
}

int find_face(const scene::Scene& scene, const Vec3& p, const Vec3& n) {
  int best = -1;
  double best_d = INFINITY;
  const double inside_tol = 1e-9 * scene.diameter();
  for (std::size_t f = 0; f < scene.faces.size(); ++f) {
    const auto& face = scene.faces[f];
    double d = std::abs(face.frame.height(p));
    if (d > 1e-6 || dot(n, face.normal) <= 0.5) continue;
    Vec2 q = face.frame.to_local(p);
    if (!point_in_polygon(face.local, q) && distance_to_boundary(face.local, q) > inside_tol)
      continue;
    if (d < best_d) {
      best_d = d;
      best = int(f);
    }
  }
  return best;
}

namespace {
// Finds the face of a probe point and the point itself moved onto that face's
// plane (it may be up to 1e-6 m off it); false if it is on no face.
bool place_on_face(const scene::Scene& scene, const ProbePoint& p, ProbeResult& r, Vec3& x) {
  r.point = p;
  r.face = find_face(scene, p.position, p.normal);
  if (r.face < 0) return false;
  const auto& face = scene.faces[r.face];
  x = p.position - face.normal * face.frame.height(p.position);
  return true;
}
}  // namespace

// The link tolerance of the hierarchical gather at probe and grid points,
// relative to the solve's. Half: on the Cornell box's default solution its
// H is closer to the path-traced reference than at the solve's tolerance
// and nearly as close as at a quarter or with the sum over every element,
// in less time; on a large mesh it is far cheaper than the sum, whose cost
// per point grows with the mesh (docs/tolerances.md, "Unknowns and
// transport"; docs/PERFORMANCE.md, "Gathers at probe and grid points").
constexpr double kGatherToleranceScale = 0.5;

struct IrradianceGather::Impl {
  Impl(const scene::Scene& sc, const pipeline::Solution& so)
      : scene(sc), s(so), rays(sc), direct(sc, rays, so.options.transport),
        source(transport_source(so)) {
    // A solution of the hierarchical transport is gathered through the
    // same hierarchy, at kGatherToleranceScale times its link tolerance: a
    // point costs about a row of the operator instead of a sum over every
    // element. The dense transport's solutions by that sum, as its rows are.
    if (so.options.transport.kind == transport::TransportKind::kHierarchical &&
        !so.options.transport.direct_only && !so.mesh.elements.empty()) {
      transport::TransportOptions o = so.options.transport;
      o.link_tolerance *= kGatherToleranceScale;
      hierarchical = std::make_unique<transport::PointGather>(
          sc, so.mesh, basis::solves_on_dofs(so.options.basis) ? &so.dofs : nullptr, rays, o,
          source);
    }
  }
  // What the solve's operator gathered: R, or R + D R for linear elements
  // with the mean correction (basis/mean_correction.h).
  static std::vector<Rgb> transport_source(const pipeline::Solution& so) {
    if (!so.mean_corrected || so.reflected.empty())
      return so.reflected;
    return basis::MeanCorrection(so.mesh, so.dofs).corrected(so.reflected);
  }
  const scene::Scene& scene;
  const pipeline::Solution& s;
  raytrace::RayScene rays;
  transport::DirectLight direct;
  std::vector<Rgb> source;
  std::unique_ptr<transport::PointGather> hierarchical;
};

IrradianceGather::IrradianceGather(const scene::Scene& scene, const pipeline::Solution& solution)
    : impl(std::make_unique<Impl>(scene, solution)) {}
IrradianceGather::~IrradianceGather() = default;
const raytrace::RayScene& IrradianceGather::rays() const { return impl->rays; }

Rgb IrradianceGather::irradiance(const Vec3& x, const Vec3& n, int face,
                                 std::uint64_t row) const {
  const scene::Scene& scene = impl->scene;
  const pipeline::Solution& s = impl->s;
  const raytrace::RayScene& rays = impl->rays;
  const std::vector<Rgb>& source = impl->source;
  std::uint64_t seed = Rng::mix(s.options.transport.seed * 0xA24BAED4963EE407ULL + row);
  Rgb h = impl->direct.irradiance(x, n, face, seed);
  if (s.options.transport.direct_only) return h;
  if (impl->hierarchical) return h + impl->hierarchical->gather(x, n, face, row);
  Rng rng(seed ^ 0x5bd1e995ULL);
  std::vector<Vec3> tri(3);
  const auto& m = s.mesh;
  if (basis::solves_on_dofs(s.options.basis)) {
    // Linear and quadratic elements: the row of K at x (higher_order_transport.h),
    // applied to R.
    const int nodes = s.dofs.nodes_per_element();
    for (std::size_t j = 0; j < m.elements.size(); ++j) {
      const auto& el = m.elements[j];
      if (el.face == face) continue;
      bool dark = true;
      for (int k = 0; k < nodes; ++k) dark = dark && source[s.dofs.dof_of(j, k)].is_zero();
      if (dark) continue;
      for (int i = 0; i < 3; ++i) tri[i] = m.vertices[el.v[i]].position;
      double f = point_polygon_form_factor(x, n, tri);
      if (f <= 0) continue;
      auto moments = transport::node_moments(rays, x, n, face, {tri[0], tri[1], tri[2]},
                                             scene.faces[el.face].normal, el.face, f, nodes,
                                             transport::adaptive_strata(f), rng);
      for (int k = 0; k < nodes; ++k) h += source[s.dofs.dof_of(j, k)] * moments[k];
    }
    return h;
  }
  for (std::size_t j = 0; j < m.elements.size(); ++j) {
    const auto& el = m.elements[j];
    if (el.face == face || source[j].is_zero()) continue;
    for (int i = 0; i < 3; ++i) tri[i] = m.vertices[el.v[i]].position;
    double f = point_polygon_form_factor(x, n, tri);
    if (f <= 0) continue;
    int strata = transport::adaptive_strata(f);
    f *= transport::visible_fraction(rays, x, n, face, tri[0], tri[1], tri[2],
                                     scene.faces[el.face].normal, el.face, strata, rng);
    h += source[j] * f;
  }
  return h;
}

std::vector<ProbeResult> probe(const scene::Scene& scene, const pipeline::Solution& s,
                               const std::vector<ProbePoint>& points) {
  IrradianceGather gather(scene, s);
  RadiosityField field(scene, s);
  std::vector<ProbeResult> out(points.size());
  tbb::parallel_for(std::size_t(0), points.size(), [&](std::size_t k) {
    raytrace::set_ray_thread_flags();
    ProbeResult& r = out[k];
    Vec3 x;
    if (!place_on_face(scene, points[k], r, x)) return;
    r.radiosity = field.radiosity(r.face, x);
    r.irradiance = gather.irradiance(x, scene.faces[r.face].normal, r.face, k);
  });
  return out;
}

std::vector<ProbeResult> reference(const scene::Scene& scene,
                                   const std::vector<ProbePoint>& points) {
  transport::ExactDirect exact(scene);
  std::vector<ProbeResult> out(points.size());
  tbb::parallel_for(std::size_t(0), points.size(), [&](std::size_t k) {
    ProbeResult& r = out[k];
    Vec3 x;
    if (!place_on_face(scene, points[k], r, x)) return;
    r.irradiance = exact.irradiance(x, scene.faces[r.face].normal, r.face);
    const auto& mat = scene.material_of(r.face);
    r.radiosity = mat.exitance + mat.reflectance * r.irradiance;
  });
  return out;
}

std::string probe_csv(const std::vector<ProbeResult>& rows, bool photometric) {
  std::ostringstream out;
  out << "x,y,z,face,B_r,B_g,B_b,H_r,H_g,H_b" << (photometric ? ",illuminance_lux,luminance_cd_m2" : "")
      << "\n";
  char buf[512];
  for (const auto& r : rows) {
    const Vec3& p = r.point.position;
    if (r.face < 0) {
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,-1,nan,nan,nan,nan,nan,nan%s\n", p.x, p.y,
                    p.z, photometric ? ",nan,nan" : "");
    } else {
      int n = std::snprintf(buf, sizeof buf,
                            "%.17g,%.17g,%.17g,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g", p.x, p.y,
                            p.z, r.face, r.radiosity[0], r.radiosity[1], r.radiosity[2],
                            r.irradiance[0], r.irradiance[1], r.irradiance[2]);
      if (photometric)
        std::snprintf(buf + n, sizeof buf - std::size_t(n), ",%.17g,%.17g",
                      illuminance_lux(r.irradiance), luminance_cd_m2(r.radiosity));
      std::strcat(buf, "\n");
    }
    out << buf;
  }
  return out.str();
}

void write_probe_csv(const std::filesystem::path& path, const std::vector<ProbeResult>& rows,
                     bool photometric) {
  write_bytes_atomically(path, probe_csv(rows, photometric));
}

}  // namespace penumbra::output
