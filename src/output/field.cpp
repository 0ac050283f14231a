#include "output/field.h"

#include <algorithm>
#include <cmath>

namespace penumbra::output {

RadiosityField::RadiosityField(const scene::Scene& sc, const pipeline::Solution& s)
    : scene(sc), sol(s), locator(s.mesh, sc.faces.size()) {}

basis::Location RadiosityField::locate(int face, const Vec3& point) const {
  return locator.locate(face, scene.faces[face].frame.to_local(point));
}

namespace {
Rgb non_negative(Rgb v) {
  for (int c = 0; c < 3; ++c) v[c] = std::max(v[c], 0.0);
  return v;
}
}  // namespace

Rgb RadiosityField::radiosity(const basis::Location& at) const {
  return non_negative(
      basis::evaluate(sol.options.basis, sol.dofs, sol.radiosity, sol.nodal_radiosity, at));
}

Rgb RadiosityField::irradiance(const basis::Location& at) const {
  // Gouraud's nodal values are averages of B for display; H stays per element.
  const basis::Kind kind =
      sol.options.basis == basis::Kind::kGouraud ? basis::Kind::kConstant : sol.options.basis;
  return non_negative(basis::evaluate(kind, sol.dofs, sol.irradiance, sol.irradiance, at));
}

Rgb RadiosityField::radiosity(int face, const Vec3& point) const {
  return radiosity(locate(face, point));
}

double auto_exposure(const scene::Scene& scene, const pipeline::Solution& s) {
  // Per element: its largest value (over its nodes for P1 and P2, whose
  // peaks lie there) and its area, so that the percentile is one of the
  // surface, whatever the mesh's density: a fine mesh at the blocks' feet
  // or along a shadow must not change the whole picture. The 97th: on the
  // Cornell box the brightest 1% of the surface (the tall block's top, the
  // nearest to the lamp) is far brighter than the next 2%, and mapping it to
  // white made the picture dim; the 97th percentile gives the same exposure
  // on the default mesh and the uniform one (by elements instead, the
  // default mesh's fine fans at the blocks' feet moved it): docs/PERFORMANCE.md,
  // "Fans at the blocks' feet".
  const bool on_dofs = basis::solves_on_dofs(s.options.basis) && s.dofs.count() > 0;
  std::vector<std::pair<double, double>> v;  // value, area
  auto collect = [&](bool emitters_too) {
    for (std::size_t e = 0; e < s.mesh.elements.size(); ++e) {
      const mesh::Element& el = s.mesh.elements[e];
      if (!emitters_too && scene.material_of(el.face).emits()) continue;
      double b = 0;
      if (on_dofs) {
        for (int k = 0; k < s.dofs.nodes_per_element(); ++k)
          b = std::max(b, s.radiosity[std::size_t(s.dofs.dof_of(e, k))].max_component());
      } else if (e < s.radiosity.size()) {
        b = s.radiosity[e].max_component();
      }
      v.push_back({b, el.area});
    }
  };
  collect(false);
  if (v.empty()) collect(true);
  if (v.empty()) return 1;
  std::sort(v.begin(), v.end());
  double total = 0;
  for (const auto& [b, a] : v) total += a;
  double p = v.back().first, sum = 0;
  for (const auto& [b, a] : v) {
    sum += a;
    if (sum >= 0.97 * total) {
      p = b;
      break;
    }
  }
  return p > 0 ? 0.85 / p : 1.0;
}

double display_linear(double exposed) { return std::clamp(exposed, 0.0, 1.0); }

unsigned char to_srgb8(double x) {
  x = display_linear(x);
  double s = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055;
  return (unsigned char)std::lround(s * 255.0);
}

}  // namespace penumbra::output
