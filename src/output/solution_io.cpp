#include "output/solution_io.h"

#include <sys/resource.h>

#include <algorithm>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <utility>
#include <nlohmann/json.hpp>

#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_depth.h"
#include "util/json_path.h"

namespace penumbra::output {
namespace {
using nlohmann::json;

json rgb_array(const std::vector<Rgb>& v) {
  json a = json::array();
  for (const Rgb& c : v) a.push_back({c[0], c[1], c[2]});
  return a;
}
std::vector<Rgb> read_rgb_array(const json& a) {
  std::vector<Rgb> v;
  v.reserve(a.size());
  for (const auto& c : a) v.emplace_back(c.at(0).get<double>(), c.at(1).get<double>(), c.at(2).get<double>());
  return v;
}
// An integer field. nlohmann's get<Int>() casts a floating-point value
// (undefined behaviour past Int's range: 1e300 as an int; 2.5 becomes 2) and
// wraps an integer past it; the writer writes these fields as integers, so
// a field read back must be one, within Int's range.
template <typename Int>
Int read_integer(const json& v, const std::string& file, const std::string& field) {
  if (v.is_number_unsigned()) {
    if (std::in_range<Int>(v.get<std::uint64_t>())) return Int(v.get<std::uint64_t>());
  } else if (v.is_number_integer()) {
    if (std::in_range<Int>(v.get<std::int64_t>())) return Int(v.get<std::int64_t>());
  }
  throw InputError(file, "malformed solution file: " + field + " is " +
                             (v.is_number() ? v.dump() : std::string(v.type_name())) +
                             " (rule: an integer from " +
                             std::to_string(std::numeric_limits<Int>::min()) + " to " +
                             std::to_string(std::numeric_limits<Int>::max()) + ")");
}
// A field that holds one of the names the writer writes: the index of the
// one it holds. Any other value is a damaged file, not a default.
std::size_t read_name(const json& v, const std::string& file, const std::string& field,
                      std::initializer_list<const char*> names) {
  if (v.is_string()) {
    std::size_t k = 0;
    for (const char* name : names) {
      if (v.get<std::string>() == name) return k;
      ++k;
    }
  }
  std::string rule;
  for (const char* name : names) rule += (rule.empty() ? "" : " or ") + std::string(name);
  throw InputError(file, "malformed solution file: " + field + " is " + v.dump() + " (rule: " + rule + ")");
}
const char* direct_name(transport::DirectMode m) {
  return m == transport::DirectMode::kExact ? "exact" : "sampled";
}
const char* solver_name(solve::Method m) {
  return m == solve::Method::kSor ? "sor" : "progressive";
}
json options_json(const pipeline::Solution& s) {
  const auto& o = s.options;
  return {{"mesh", o.mesh},
          {"basis", basis::kind_name(o.basis)},
          {"max_edge", s.max_edge},
          {"direct", direct_name(o.transport.direct)},
          {"direct_only", o.transport.direct_only},
          {"direct_samples", o.transport.direct_samples},
          {"visibility_samples", o.transport.visibility_samples},
          {"seed", o.transport.seed},
          {"transport", o.transport.kind == transport::TransportKind::kDense ? "dense" : "hierarchical"},
          {"link_tolerance", o.transport.link_tolerance},
          {"receiver_groups", o.transport.receiver_groups},
          {"indirect_mesh", o.indirect_mesh},
          {"gather_accuracy", o.gather_accuracy},
          {"solver", solver_name(o.solver.method)},
          {"relaxation", o.solver.relaxation},
          {"tolerance", o.solver.tolerance},
          {"threads", o.threads},
          {"significance", o.critical.significance},
          {"contact", o.critical.contact},
          {"eee", o.critical.eee},
          {"layers", o.layers && o.mesh == "discontinuity" && o.basis == basis::Kind::kLinear},
          {"mean_correction", s.mean_corrected},
          {"secondary_sources", o.mesh == "discontinuity" ? o.secondary_sources : 0},
          {"collocation_inset", s.collocation_inset}};
}
}  // namespace

std::size_t peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return std::size_t(u.ru_maxrss) * 1024;  // Linux reports kilobytes
}

std::string scene_hash_text(std::uint64_t hash) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", (unsigned long long)hash);
  return text;
}

void check_scene_matches(const scene::Scene& scene, const pipeline::Solution& s) {
  if (scene.faces.size() != s.mesh.face_elements.size())
    throw InputError(s.scene_path, "scene changed since it was solved (it has " +
                                       std::to_string(scene.faces.size()) + " faces, the solution " +
                                       std::to_string(s.mesh.face_elements.size()) + "); solve it again");
  if (s.scene_hash == 0) return;
  const std::uint64_t now = scene::content_hash(scene);
  if (now != s.scene_hash)
    throw InputError(s.scene_path, "scene changed since it was solved (content hash " + scene_hash_text(now) +
                                       ", the solution's " + scene_hash_text(s.scene_hash) +
                                       "); solve it again");
}

void write_solution(const std::filesystem::path& path, const pipeline::Solution& s) {
  json j;
  j["format"] = "penumbra-solution-1";
  const std::string scene = std::filesystem::absolute(s.scene_path).string();
  j["scene"] = utf8_for_display(scene);
  if (!is_utf8(scene)) j["scene_bytes"] = hex_bytes(scene);  // the path itself (util/json_path.h)
  j["scene_hash"] = scene_hash_text(s.scene_hash);
  j["options"] = options_json(s);
  json verts = json::array();
  for (const auto& v : s.mesh.vertices)
    verts.push_back({v.position.x, v.position.y, v.position.z, v.local.x, v.local.y, v.face});
  json els = json::array();
  for (const auto& e : s.mesh.elements)
    els.push_back({e.face, e.v[0], e.v[1], e.v[2], e.edge_degree[0], e.edge_degree[1],
                   e.edge_degree[2]});
  j["mesh"] = {{"vertices", verts},
               {"elements", els},
               {"faces", s.mesh.face_elements.size()},
               {"min_angle_degrees", s.mesh.min_angle_degrees}};
  json crit = json::array();
  for (const auto& c : s.critical) {
    crit.push_back({c.face, c.a.x, c.a.y, c.b.x, c.b.y, c.degree, c.emitter, discontinuity::curve_kind_name(c.kind),
                    c.occluder, c.vertex, c.edge});
    // An EEE segment adds its second occluder edge, its emitter edge and
    // its polyline.
    if (c.kind == discontinuity::CurveKind::kEEE)
      for (int v : {c.occluder2, c.edge2, c.emitter_edge, c.curve}) crit.back().push_back(v);
  }
  j["critical"] = crit;
  j["reflected"] = rgb_array(s.reflected);
  j["radiosity"] = rgb_array(s.radiosity);
  j["irradiance"] = rgb_array(s.irradiance);
  write_bytes_atomically(path, j.dump());
}

pipeline::Solution read_solution(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "cannot open solution (run `penumbra solve` first)");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  check_json_depth(text, path.string());
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(path.string(), std::string("not a valid solution file: ") + e.what());
  }
  // Compared as JSON values: value("format", "") throws nlohmann's
  // type_error where "format" is not a string.
  if (!j.is_object() || !j.contains("format") || j["format"] != "penumbra-solution-1")
    throw InputError(path.string(), "not a Penumbra solution file");
  pipeline::Solution s;
  const std::string file = path.string();
  auto integer = [&file](const json& v, const std::string& field) {
    return read_integer<int>(v, file, field);
  };
  try {
    s.scene_path = j["scene"].get<std::string>();
    if (j.contains("scene_bytes") && !bytes_of_hex(j["scene_bytes"].get<std::string>(), s.scene_path))
      throw InputError(path.string(), "malformed solution file: scene_bytes is not hexadecimal");
    if (j.contains("scene_hash")) {
      const std::string text = j["scene_hash"].get<std::string>();
      char* end = nullptr;
      s.scene_hash = text.size() == 16 ? std::strtoull(text.c_str(), &end, 16) : 0;
      if (text.size() != 16 || end != text.c_str() + 16 || s.scene_hash == 0)
        throw InputError(path.string(), "malformed solution file: scene_hash is not 16 hexadecimal digits");
    }
    const json& o = j["options"];
    s.options.mesh = read_name(o.at("mesh"), file, "options.mesh", {"uniform", "discontinuity"}) == 0
                         ? "uniform"
                         : "discontinuity";
    // parse_kind's error names the option basis; here the name comes from
    // the file.
    const std::string basis_name = o.at("basis").get<std::string>();
    try {
      s.options.basis = basis::parse_kind(basis_name);
    } catch (const InputError&) {
      throw InputError(path.string(), "malformed solution file: options.basis '" + basis_name +
                                          "' is not constant, gouraud, linear or quadratic");
    }
    s.max_edge = o.at("max_edge").get<double>();
    s.options.max_edge = s.max_edge;
    s.options.transport.direct = read_name(o.at("direct"), file, "options.direct", {"exact", "sampled"}) == 0
                                     ? transport::DirectMode::kExact
                                     : transport::DirectMode::kSampled;
    s.options.transport.direct_only = o.at("direct_only").get<bool>();
    s.options.transport.direct_samples = integer(o.at("direct_samples"), "options.direct_samples");
    s.options.transport.visibility_samples = integer(o.at("visibility_samples"), "options.visibility_samples");
    s.options.transport.seed = read_integer<std::uint64_t>(o.at("seed"), file, "options.seed");
    s.collocation_inset = o.value("collocation_inset", 0.0);
    // Solutions written before the hierarchical transport have no field:
    // they were dense.
    s.options.transport.kind =
        !o.contains("transport") ||
                read_name(o.at("transport"), file, "options.transport", {"dense", "hierarchical"}) == 0
            ? transport::TransportKind::kDense
            : transport::TransportKind::kHierarchical;
    s.options.transport.link_tolerance = o.value("link_tolerance", 0.15);
    // Solutions written before receiver groups walked every point alone.
    s.options.transport.receiver_groups = o.value("receiver_groups", false);
    s.options.indirect_mesh = o.value("indirect_mesh", 0.0);
    // Solutions written before the gather cache gathered at every point.
    s.options.gather_accuracy = o.value("gather_accuracy", 0.0);
    // Solutions written before the correction existed gathered plain P1.
    s.mean_corrected = o.value("mean_correction", false);
    s.options.secondary_sources = o.value("secondary_sources", 0);
    s.options.transport.mean_correction = s.mean_corrected;
    s.options.solver.method = read_name(o.at("solver"), file, "options.solver", {"sor", "progressive"}) == 0
                                  ? solve::Method::kSor
                                  : solve::Method::kProgressive;
    for (const auto& v : j["mesh"]["vertices"]) {
      mesh::Vertex mv;
      mv.position = {v.at(0).get<double>(), v.at(1).get<double>(), v.at(2).get<double>()};
      mv.local = {v.at(3).get<double>(), v.at(4).get<double>()};
      mv.face = integer(v.at(5), "mesh.vertices[" + std::to_string(s.mesh.vertices.size()) + "][5]");
      s.mesh.vertices.push_back(mv);
    }
    for (const auto& e : j["mesh"]["elements"]) {
      mesh::Element me;
      const std::string at = "mesh.elements[" + std::to_string(s.mesh.elements.size()) + "][";
      me.face = integer(e.at(0), at + "0]");
      for (int k = 0; k < 3; ++k) {
        me.v[k] = integer(e.at(1 + k), at + std::to_string(1 + k) + "]");
        const int degree = integer(e.at(4 + k), at + std::to_string(4 + k) + "]");
        if (degree < mesh::kBoundary || degree > 2)
          throw InputError(path.string(), "malformed solution file: element " +
                                              std::to_string(s.mesh.elements.size()) + ": edge degree " +
                                              std::to_string(degree) + " not in -2..2");
        me.edge_degree[k] = std::int8_t(degree);
      }
      s.mesh.elements.push_back(me);
    }
    // A face count no larger than the vertices (every meshed face has three
    // of its own), so that a damaged count cannot allocate without bound.
    const std::int64_t faces = read_integer<std::int64_t>(j["mesh"]["faces"], file, "mesh.faces");
    if (faces < 0 || std::uint64_t(faces) > std::max<std::size_t>(1, s.mesh.vertices.size()))
      throw InputError(path.string(), "malformed solution file: mesh.faces " + std::to_string(faces) +
                                          " does not fit its " + std::to_string(s.mesh.vertices.size()) +
                                          " vertices");
    const std::string defect = mesh::mesh_defect(s.mesh, std::size_t(faces));
    if (!defect.empty()) throw InputError(path.string(), "malformed solution file: mesh " + defect);
    mesh::finish_mesh(s.mesh, std::size_t(faces));
    s.mesh.min_angle_degrees = j["mesh"]["min_angle_degrees"].get<double>();
    for (const auto& c : j.value("critical", json::array())) {
      discontinuity::CriticalSegment seg;
      const std::string at = "critical[" + std::to_string(s.critical.size()) + "][";
      auto field = [&](int k) { return integer(c.at(std::size_t(k)), at + std::to_string(k) + "]"); };
      seg.face = field(0);
      if (seg.face < 0 || std::size_t(seg.face) >= s.mesh.face_elements.size())
        throw InputError(path.string(), "malformed solution file: critical segment on face " +
                                            std::to_string(seg.face) + ", out of range");
      seg.a = {c.at(1).get<double>(), c.at(2).get<double>()};
      seg.b = {c.at(3).get<double>(), c.at(4).get<double>()};
      seg.degree = field(5);
      seg.emitter = field(6);
      if (!discontinuity::parse_curve_kind(c.at(7).get<std::string>(), seg.kind))
        throw InputError(path.string(), "malformed solution file: critical segment of unknown kind \"" +
                                            c.at(7).get<std::string>() + "\"");
      seg.occluder = field(8);
      seg.vertex = field(9);
      seg.edge = field(10);
      if (seg.kind == discontinuity::CurveKind::kEEE) {
        seg.occluder2 = field(11);
        seg.edge2 = field(12);
        seg.emitter_edge = field(13);
        seg.curve = field(14);
      }
      s.critical.push_back(seg);
    }
    s.reflected = read_rgb_array(j["reflected"]);
    s.radiosity = read_rgb_array(j["radiosity"]);
    s.irradiance = read_rgb_array(j["irradiance"]);
  } catch (const json::exception& e) {
    throw InputError(path.string(), std::string("malformed solution file: ") + e.what());
  }
  s.dofs = basis::dofs_for(s.options.basis, s.mesh, s.collocation_inset);
  const std::size_t unknowns = std::size_t(pipeline::unknown_count(s));
  if (s.reflected.size() != unknowns || s.radiosity.size() != unknowns ||
      s.irradiance.size() != unknowns)
    throw InputError(path.string(), "malformed solution file: " + std::to_string(unknowns) +
                                        " unknowns expected for its mesh and basis");
  s.nodal_radiosity = basis::solves_on_dofs(s.options.basis)
                          ? s.radiosity
                          : basis::dof_averages(s.mesh, s.dofs, s.radiosity);
  return s;
}

void write_stats(const std::filesystem::path& path, const scene::Scene& scene,
                 const pipeline::Solution& s) {
  std::size_t emitters = 0;
  for (std::size_t f = 0; f < scene.faces.size(); ++f)
    if (scene.material_of(int(f)).emits()) ++emitters;
  json j;
  j["scene"] = utf8_for_display(s.scene_path);
  j["faces"] = scene.faces.size();
  j["emitters"] = emitters;
  j["point_lights"] = scene.point_lights.size();
  j["elements"] = s.mesh.elements.size();
  j["dofs"] = pipeline::unknown_count(s);  // constant and Gouraud: one unknown per element
  j["contact_segments"] = std::count_if(s.critical.begin(), s.critical.end(), [](const auto& c) {
    return c.kind == discontinuity::CurveKind::kContact;
  });
  j["eee_segments"] = std::count_if(s.critical.begin(), s.critical.end(), [](const auto& c) {
    return c.kind == discontinuity::CurveKind::kEEE;
  });
  j["vertices"] = s.mesh.vertices.size();
  j["critical_segments"] = s.critical.size();
  {
    std::size_t by_degree[3] = {0, 0, 0};
    for (const auto& c : s.critical)
      if (c.degree >= 0 && c.degree <= 2) ++by_degree[c.degree];
    // The segments of each source class, by the names lines.json uses.
    json by_kind = json::object();
    for (discontinuity::CurveKind k : {discontinuity::CurveKind::kEV, discontinuity::CurveKind::kVE,
                                       discontinuity::CurveKind::kPlane, discontinuity::CurveKind::kContact,
                                       discontinuity::CurveKind::kProximity, discontinuity::CurveKind::kEEE})
      by_kind[discontinuity::curve_kind_name(k)] =
          std::count_if(s.critical.begin(), s.critical.end(), [k](const auto& c) { return c.kind == k; });
    const auto& dc = s.discontinuity.curves;
    const auto& dm = s.discontinuity.mesh;
    // Segments of reflected light: their emitter is a face that does not emit.
    json secondary_faces = json::array();
    for (const auto& src : s.discontinuity.secondary)
      secondary_faces.push_back({{"face", src.face},
                                 {"source", scene.faces[std::size_t(src.face)].source},
                                 {"power_watts", src.power},
                                 {"radiosity", {src.radiosity[0], src.radiosity[1], src.radiosity[2]}}});
    const auto secondary_count = std::count_if(s.critical.begin(), s.critical.end(), [&](const auto& c) {
      return c.emitter >= 0 && !scene.material_of(c.emitter).emits();
    });
    j["discontinuity"] = {{"wedges", dc.wedges},
                          {"contact_pairs", dc.contact_pairs},
                          {"contact_snapped_ends", dc.contact_snapped_ends},
                          {"proximity_segments", dc.proximity_segments},
                          {"eee_pairs", dc.eee_pairs},
                          {"eee_blocked_pairs", dc.eee_blocked_pairs},
                          {"eee_blocked_triples", dc.eee_blocked_triples},
                          {"eee_triples", dc.eee_triples},
                          {"eee_curves", dc.eee_curves},
                          {"candidate_pairs", dc.candidate_pairs},
                          {"culled_pairs", dc.culled_pairs},
                          {"power_culled_pairs", dc.power_culled_pairs},
                          {"out_of_reach_pairs", dc.out_of_reach_pairs},
                          {"outline_pairs", dc.outline_pairs},
                          {"hidden_pairs", dc.hidden_pairs},
                          {"secondary_sources", secondary_faces},
                          {"secondary_segments", secondary_count},
                          {"segments_by_degree", {by_degree[0], by_degree[1], by_degree[2]}},
                          {"segments_by_kind", by_kind},
                          {"snapped_points", dm.snapped_points},
                          {"steiner_points", dm.steiner_points},
                          {"layer_points", dm.layer_points},
                          {"layer_rows", dm.layer_rows},
                          {"light_queries", dm.light_queries},
                          {"seconds_light", dm.seconds_light},
                          {"thin_elements", dm.thin_elements},
                          {"flat_elements", dm.flat_elements},
                          {"min_angle_outside_thin_parts", dm.min_angle_outside_thin_parts},
                          {"unsnapped_faces", dm.unsnapped_faces}};
  }
  j["min_angle_degrees"] = s.mesh.min_angle_degrees;
  j["options"] = options_json(s);
  j["solver"] = {{"iterations", s.iterations},
                 {"residual", s.residual},
                 {"converged", s.converged},
                 {"residual_history", s.residual_history}};
  j["rays"] = {{"matrix", s.matrix_rays}, {"direct", s.direct_rays}};
  if (s.options.transport.kind == transport::TransportKind::kHierarchical) {
    const auto& h = s.hierarchy;
    j["hierarchy"] = {{"nodes", h.nodes},
                      {"face_nodes", h.face_nodes},
                      {"hidden_nodes", h.hidden_nodes},
                      {"receiver_groups", h.receiver_groups},
                      {"group_links", h.group_links},
                      {"group_hidden", h.group_hidden},
                      {"links", h.links},
                      {"near_entries", h.near_entries},
                      {"bytes", h.bytes},
                      {"estimated_bytes", h.estimated_bytes},
                      {"links_per_unknown", pipeline::unknown_count(s) > 0
                                                ? double(h.links) / pipeline::unknown_count(s)
                                                : 0.0}};
  }
  if (s.options.indirect_mesh > 0 && !s.options.transport.direct_only) {
    const auto& g = s.indirect;
    j["indirect"] = {{"max_edge", s.options.indirect_mesh},
                     {"unknowns", g.unknowns},
                     {"iterations", g.iterations},
                     {"matrix_rays", g.matrix_rays},
                     {"links", g.hierarchy.links},
                     {"near_entries", g.hierarchy.near_entries},
                     {"bytes", g.hierarchy.bytes},
                     {"seconds_solve", g.seconds_solve},
                     {"gathers", g.gathers},
                     {"gather_levels", g.gather_levels},
                     {"seconds_gather", g.seconds_gather}};
  }
  j["seconds"] = {{"critical", s.seconds.critical},
                  {"mesh", s.seconds.mesh},
                  {"transport", s.seconds.transport},
                  {"direct", s.seconds.direct},
                  {"interreflection", s.seconds.interreflection},
                  {"solve", s.seconds.solve},
                  {"total", s.seconds.total}};
  j["peak_rss_bytes"] = peak_rss_bytes();
  // Totals a lighting designer or thermal engineer asks for first.
  Rgb power_emitted, power_absorbed;
  for (int i = 0; i < pipeline::unknown_count(s); ++i) {
    const auto& m = scene.material_of(pipeline::unknown_face(s, i));
    const double w = pipeline::unknown_weight(s, i);
    power_emitted += m.exitance * w;
    power_absorbed += (Rgb::all(1.0) - m.reflectance) * s.irradiance[i] * w;
  }
  for (const auto& l : scene.point_lights) power_emitted += l.intensity * (4 * kPi);
  j["emitted_power_watts"] = {power_emitted[0], power_emitted[1], power_emitted[2]};
  j["absorbed_power_watts"] = {power_absorbed[0], power_absorbed[1], power_absorbed[2]};
  write_bytes_atomically(path, j.dump(2) + "\n");
}

}  // namespace penumbra::output
