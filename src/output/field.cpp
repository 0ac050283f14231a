#include "output/field.h"

#include <algorithm>
#include <cmath>

namespace penumbra::output {

RadiosityField::RadiosityField(const scene::Scene& sc, const pipeline::Solution& s)
    : scene(sc), sol(s), locator(s.mesh, sc.faces.size()) {}

basis::Location RadiosityField::locate(int face, const Vec3& point) const {
  return locator.locate(face, scene.faces[face].frame.to_local(point));
}

Rgb RadiosityField::radiosity(const basis::Location& at) const {
  return basis::evaluate(sol.options.basis, sol.dofs, sol.radiosity, sol.nodal_radiosity, at);
}

Rgb RadiosityField::irradiance(const basis::Location& at) const {
  // Gouraud's nodal values are averages of B for display; H stays per element.
  const basis::Kind kind =
      sol.options.basis == basis::Kind::kGouraud ? basis::Kind::kConstant : sol.options.basis;
  return basis::evaluate(kind, sol.dofs, sol.irradiance, sol.irradiance, at);
}

Rgb RadiosityField::radiosity(int face, const Vec3& point) const {
  return radiosity(locate(face, point));
}

double auto_exposure(const scene::Scene& scene, const pipeline::Solution& s) {
  std::vector<double> v;
  for (int i = 0; i < pipeline::unknown_count(s); ++i)
    if (!scene.material_of(pipeline::unknown_face(s, i)).emits())
      v.push_back(s.radiosity[i].max_component());
  if (v.empty())
    for (const Rgb& b : s.radiosity) v.push_back(b.max_component());
  if (v.empty()) return 1;
  std::sort(v.begin(), v.end());
  double p = v[std::min(v.size() - 1, std::size_t(0.99 * double(v.size())))];
  return p > 0 ? 0.85 / p : 1.0;
}

double display_linear(double exposed) { return std::clamp(exposed, 0.0, 1.0); }

unsigned char to_srgb8(double x) {
  x = display_linear(x);
  double s = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055;
  return (unsigned char)std::lround(s * 255.0);
}

}  // namespace penumbra::output
