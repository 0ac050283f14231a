#include "basis/basis.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace penumbra::basis {

Kind parse_kind(const std::string& name) {
  if (name == "constant") return Kind::kConstant;
  if (name == "gouraud") return Kind::kGouraud;
  if (name == "linear") return Kind::kLinear;
  if (name == "quadratic") return Kind::kQuadratic;
  throw OptionError(
      "basis", "unknown basis '" + name + "' (expected constant, gouraud, linear or quadratic)");
}

std::string kind_name(Kind kind) {
  switch (kind) {
    case Kind::kConstant: return "constant";
    case Kind::kGouraud: return "gouraud";
    case Kind::kQuadratic: return "quadratic";
    default: return "linear";
  }
}

Dofs dofs_for(Kind kind, const mesh::Mesh& mesh, double min_inset) {
  return kind == Kind::kQuadratic ? quadratic_dofs(mesh, min_inset) : linear_dofs(mesh, min_inset);
}

namespace {
std::array<double, 3> barycentric(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& p) {
  double d = cross(b - a, c - a);
  if (d == 0) return {1.0 / 3, 1.0 / 3, 1.0 / 3};
  double l1 = cross(p - a, c - a) / d;  // weight of b
  double l2 = cross(b - a, p - a) / d;  // weight of c
  return {1 - l1 - l2, l1, l2};
}
}  // namespace

Locator::Locator(const mesh::Mesh& m, std::size_t face_count) : mesh(m), grids(face_count) {
  for (std::size_t f = 0; f < face_count && f < m.face_elements.size(); ++f) {
    Grid& g = grids[f];
    const auto& els = m.face_elements[f];
    if (els.empty()) continue;
    g.lo = {INFINITY, INFINITY};
    g.hi = {-INFINITY, -INFINITY};
    for (int e : els)
      for (int v : m.elements[e].v) {
        const Vec2& p = m.vertices[v].local;
        g.lo = {std::min(g.lo.x, p.x), std::min(g.lo.y, p.y)};
        g.hi = {std::max(g.hi.x, p.x), std::max(g.hi.y, p.y)};
      }
    int side = std::max(1, int(std::sqrt(double(els.size()))));
    g.nx = g.ny = side;
    g.cells.assign(std::size_t(side) * side, {});
    Vec2 ext = g.hi - g.lo;
    auto cell_of = [&](double v, double lo, double e, int n) {
      if (e <= 0) return 0;
      return std::clamp(int((v - lo) / e * n), 0, n - 1);
    };
    for (int e : els) {
      Vec2 lo{INFINITY, INFINITY}, hi{-INFINITY, -INFINITY};
      for (int v : m.elements[e].v) {
        const Vec2& p = m.vertices[v].local;
        lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
        hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
      }
      int x0 = cell_of(lo.x, g.lo.x, ext.x, g.nx), x1 = cell_of(hi.x, g.lo.x, ext.x, g.nx);
      int y0 = cell_of(lo.y, g.lo.y, ext.y, g.ny), y1 = cell_of(hi.y, g.lo.y, ext.y, g.ny);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) g.cells[std::size_t(y) * g.nx + x].push_back(e);
    }
  }
}

Location Locator::locate(int face, const Vec2& p) const {
  Location best;
  if (face < 0 || std::size_t(face) >= grids.size()) return best;
  const Grid& g = grids[face];
  if (g.cells.empty()) return best;
  double best_score = -INFINITY;
  auto consider = [&](int e) {
    const auto& el = mesh.elements[e];
    auto bc = barycentric(mesh.vertices[el.v[0]].local, mesh.vertices[el.v[1]].local,
                          mesh.vertices[el.v[2]].local, p);
    double score = std::min({bc[0], bc[1], bc[2]});
    if (score > best_score) {
      best_score = score;
      best.element = e;
      best.barycentric = bc;
    }
  };
  Vec2 ext = g.hi - g.lo;
  int cx = ext.x > 0 ? std::clamp(int((p.x - g.lo.x) / ext.x * g.nx), 0, g.nx - 1) : 0;
  int cy = ext.y > 0 ? std::clamp(int((p.y - g.lo.y) / ext.y * g.ny), 0, g.ny - 1) : 0;
  for (int e : g.cells[std::size_t(cy) * g.nx + cx]) consider(e);
  if (best_score < -1e-9) {  // not inside any element of the cell: search the face
    for (int e : mesh.face_elements[face]) consider(e);
  }
  if (best.element >= 0 && best_score < 0) {
    // Outside (by rounding, or off the face): clamp to the element.
    double s = 0;
    for (double& b : best.barycentric) {
      b = std::max(b, 0.0);
      s += b;
    }
    for (double& b : best.barycentric) b /= s;
  }
  return best;
}

Rgb evaluate(Kind kind, const Dofs& dofs,
             const std::vector<Rgb>& element_values, const std::vector<Rgb>& dof_values,
             const Location& at) {
  if (at.element < 0) return Rgb{};
  if (kind == Kind::kConstant) return element_values[at.element];
  if (kind == Kind::kQuadratic) {
    const auto& node = dofs.node[at.element];
    const std::array<double, 6> phi = quadratic_shape(at.barycentric);
    Rgb v;
    for (int k = 0; k < 6; ++k) v += dof_values[node[k]] * phi[k];
    return v;
  }
  const auto& corner = dofs.corner[at.element];
  Rgb v;
  for (int k = 0; k < 3; ++k) v += dof_values[corner[k]] * at.barycentric[k];
  return v;
}

}  // namespace penumbra::basis
