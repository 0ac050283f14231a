#include "output/error.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <nlohmann/json.hpp>

#include "transport/exact_direct.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_depth.h"
#include "util/json_path.h"
#include "util/progress.h"

namespace penumbra::output {
namespace {

struct ElementSums {
  std::array<double, 3> difference{0, 0, 0};  // integral of (b - reference)^2
  std::array<double, 3> reference{0, 0, 0};   // integral of reference^2
};

// Integrates over one triangle (corners a, b, c in world coordinates, area
// `area`) split into n x n sub-triangles of the barycentric grid with step
// 1/n: n(n+1)/2 upward ones (i, j), (i+1, j), (i, j+1) and n(n-1)/2 downward
// ones (i+1, j), (i+1, j+1), (i, j+1), all congruent, of area `area` / n^2.
ElementSums integrate_element(int face, const Vec3& a, const Vec3& b, const Vec3& c, double area,
                              int n, const TriangleRule& rule, const SurfaceFunction& f,
                              const SurfaceFunction& ref) {
  ElementSums sums;
  const double inv_n = 1.0 / n;
  const double sub_area = area * inv_n * inv_n;
  // (s, t): weights of b and c; the point is a + s (b - a) + t (c - a).
  auto sub_triangle = [&](double s0, double t0, double s1, double t1, double s2, double t2) {
    for (std::size_t q = 0; q < rule.points.size(); ++q) {
      const auto& l = rule.points[q];
      double s = (l[0] * s0 + l[1] * s1 + l[2] * s2) * inv_n;
      double t = (l[0] * t0 + l[1] * t1 + l[2] * t2) * inv_n;
      Vec3 x = a * (1 - s - t) + b * s + c * t;
      Rgb v = f(face, x), r = ref(face, x);
      double w = rule.weights[q] * sub_area;
      for (int k = 0; k < 3; ++k) {
        double d = v[k] - r[k];
        sums.difference[k] += w * d * d;
        sums.reference[k] += w * r[k] * r[k];
      }
    }
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; i + j < n; ++j) {
      sub_triangle(i, j, i + 1, j, i, j + 1);
      if (i + j + 2 <= n) sub_triangle(i + 1, j, i + 1, j + 1, i, j + 1);
    }
  return sums;
}

double ratio(double num, double den) {
  if (num == 0) return 0;
  return den > 0 ? num / den : std::numeric_limits<double>::infinity();
}

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json rgb_json(const Rgb& v) {
  return {number_or_null(v[0]), number_or_null(v[1]), number_or_null(v[2])};
}

}  // namespace

const TriangleRule& dunavant7() {
  // Dunavant's degree-5 rule in closed form: the centroid and two orbits of
  // three points, (1 - 2 a, a, a) with a = (6 -+ sqrt 15) / 21, weights
  // (155 -+ sqrt 15) / 1200 and 9/40 for the centroid.
  static const TriangleRule rule = [] {
    TriangleRule r;
    r.name = "dunavant-7";
    r.degree = 5;
    const double s15 = std::sqrt(15.0);
    r.points.push_back({1.0 / 3, 1.0 / 3, 1.0 / 3});
    r.weights.push_back(9.0 / 40);
    for (double sign : {-1.0, 1.0}) {
      double a = (6 + sign * s15) / 21, w = (155 + sign * s15) / 1200;
      double o = 1 - 2 * a;
      for (const std::array<double, 3>& p :
           {std::array<double, 3>{o, a, a}, std::array<double, 3>{a, o, a},
            std::array<double, 3>{a, a, o}}) {
        r.points.push_back(p);
        r.weights.push_back(w);
      }
    }
    return r;
  }();
  return rule;
}

L2Difference l2_difference(const mesh::Mesh& m, const SurfaceFunction& f,
                           const SurfaceFunction& ref, const L2Options& o) {
  if (o.level < 0 || o.level > kMaxErrorLevel)
    throw OptionError("level", "subdivision level must be between 0 and " +
                                   std::to_string(kMaxErrorLevel) + ", got " +
                                   std::to_string(o.level));
  const TriangleRule& rule = dunavant7();
  const int n = 1 << o.level;
  const std::size_t count = m.elements.size();
  std::vector<ElementSums> per_element(count);
  {
    std::optional<Progress> progress;
    if (o.show_progress) progress.emplace("error quadrature", count);
    tbb::parallel_for(std::size_t(0), count, [&](std::size_t e) {
      const mesh::Element& el = m.elements[e];
      per_element[e] = integrate_element(el.face, m.vertices[el.v[0]].position,
                                         m.vertices[el.v[1]].position,
                                         m.vertices[el.v[2]].position, el.area, n, rule, f, ref);
      if (progress) progress->advance();
    });
  }
  std::array<double, 3> diff{0, 0, 0}, norm{0, 0, 0};
  L2Difference r;
  for (std::size_t e = 0; e < count; ++e) {
    for (int k = 0; k < 3; ++k) {
      diff[k] += per_element[e].difference[k];
      norm[k] += per_element[e].reference[k];
    }
    r.area += m.elements[e].area;
  }
  double diff_all = 0, norm_all = 0;
  for (int k = 0; k < 3; ++k) {
    r.absolute[k] = std::sqrt(diff[k]);
    r.reference_norm[k] = std::sqrt(norm[k]);
    r.relative[k] = ratio(r.absolute[k], r.reference_norm[k]);
    diff_all += diff[k];
    norm_all += norm[k];
  }
  r.summary_absolute = std::sqrt(diff_all);
  r.summary_relative = ratio(std::sqrt(diff_all), std::sqrt(norm_all));
  r.elements = count;
  r.points = std::uint64_t(count) * rule.points.size() * std::uint64_t(n) * std::uint64_t(n);
  r.level = o.level;
  return r;
}

SurfaceFunction reflected_radiosity(const scene::Scene& scene, const RadiosityField& field) {
  return [&scene, &field](int face, const Vec3& x) {
    return field.radiosity(face, x) - scene.material_of(face).exitance;
  };
}

L2Difference error_against_exact(const scene::Scene& scene, const pipeline::Solution& s,
                                 const L2Options& o, const std::string& where) {
  if (!s.options.transport.direct_only)
    throw InputError(where,
                     "the solution includes interreflection, but the exact reference is direct "
                     "light only (solve with " +
                         option("direct_only") + ", or compare with a finer solution)");
  RadiosityField field(scene, s);
  transport::ExactDirect exact(scene);
  SurfaceFunction reference = [&](int face, const Vec3& x) {
    return scene.material_of(face).reflectance *
           exact.irradiance(x, scene.faces[face].normal, face);
  };
  return l2_difference(s.mesh, reflected_radiosity(scene, field), reference, o);
}

L2Difference error_between(const scene::Scene& scene, const pipeline::Solution& s,
                           const pipeline::Solution& ref, const L2Options& o,
                           const std::string& where, const std::string& reference_where,
                           bool* used_reference_mesh) {
  namespace fs = std::filesystem;
  std::error_code ec1, ec2;
  fs::path a = fs::weakly_canonical(s.scene_path, ec1), b = fs::weakly_canonical(ref.scene_path, ec2);
  if (ec1 || ec2 || a != b)
    throw InputError(where + " vs " + reference_where,
                     "the solutions are of different scenes (" + s.scene_path + " and " +
                         ref.scene_path + "); only solutions of one scene can be compared");
  if (s.mesh.face_elements.size() != ref.mesh.face_elements.size() ||
      s.mesh.face_elements.size() != scene.faces.size())
    throw InputError(where + " vs " + reference_where,
                     "the solutions have different face counts (" +
                         std::to_string(s.mesh.face_elements.size()) + " and " +
                         std::to_string(ref.mesh.face_elements.size()) + ", scene " +
                         std::to_string(scene.faces.size()) +
                         "): the scene changed between the solves");
  RadiosityField field(scene, s), ref_field(scene, ref);
  bool use_ref = ref.mesh.elements.size() > s.mesh.elements.size();
  if (used_reference_mesh) *used_reference_mesh = use_ref;
  return l2_difference(use_ref ? ref.mesh : s.mesh, reflected_radiosity(scene, field),
                       reflected_radiosity(scene, ref_field), o);
}

std::optional<std::size_t> read_stats_dofs(const std::filesystem::path& out_dir) {
  std::ifstream in(out_dir / "stats.json");
  if (!in) return std::nullopt;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  check_json_depth(text, (out_dir / "stats.json").string());
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("dofs") ||
      !j["dofs"].is_number_unsigned())
    return std::nullopt;
  return j["dofs"].get<std::size_t>();
}

void write_error_json(const std::filesystem::path& path, const ErrorReport& r) {
  using nlohmann::json;
  const TriangleRule& rule = dunavant7();
  const L2Difference& l2 = r.l2;
  json j;
  j["format"] = "penumbra-error-1";
  j["solution"] = utf8_for_display(r.solution);
  j["scene"] = utf8_for_display(r.scene);
  j["reference"] = utf8_for_display(r.reference);
  j["quantity"] = "reflected radiosity B - E, W/m^2";
  j["quadrature"] = {{"rule", rule.name},
                     {"degree", rule.degree},
                     {"level", l2.level},
                     {"sub_triangles_per_element", std::uint64_t(1) << (2 * l2.level)},
                     {"mesh", r.quadrature_mesh},
                     {"elements", l2.elements},
                     {"points", l2.points}};
  j["elements"] = r.elements;
  j["dofs"] = r.dofs ? json(*r.dofs) : json(nullptr);
  if (r.reference != "exact") {
    j["reference_elements"] = r.reference_elements;
    j["reference_dofs"] = r.reference_dofs ? json(*r.reference_dofs) : json(nullptr);
  }
  j["area"] = l2.area;
  j["absolute"] = rgb_json(l2.absolute);
  j["relative"] = rgb_json(l2.relative);
  j["reference_norm"] = rgb_json(l2.reference_norm);
  j["summary"] = {{"relative", number_or_null(l2.summary_relative)},
                  {"absolute", l2.summary_absolute},
                  {"definition",
                   "relative L2 error of the RGB function: sqrt(sum of squared channel "
                   "absolutes) / sqrt(sum of squared channel reference norms)"}};
  j["seconds"] = r.seconds;
  write_bytes_atomically(path, j.dump(2) + "\n");
}

}  // namespace penumbra::output
