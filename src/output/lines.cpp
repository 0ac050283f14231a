#include "output/lines.h"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "discontinuity/eee.h"
#include "util/atomic_file.h"

namespace penumbra::output {


std::string lines_json(const scene::Scene& scene,
                       const std::vector<discontinuity::CriticalSegment>& segments) {
  nlohmann::json segs = nlohmann::json::array();
  nlohmann::json eee = nlohmann::json::array();
  const double bound = discontinuity::eee_deviation_bound(scene);
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const auto& c = segments[i];
    const auto& fr = scene.faces[c.face].frame;
    Vec3 a = fr.to_world(c.a), b = fr.to_world(c.b);
    // A contact curve has no emitter (discontinuity::kNoEmitter): null.
    nlohmann::json emitter = nullptr;
    if (c.emitter != discontinuity::kNoEmitter) emitter = c.emitter;
    nlohmann::json seg = {{"face", c.face},
                          {"a", {a.x, a.y, a.z}},
                          {"b", {b.x, b.y, b.z}},
                          {"degree", c.degree},
                          {"emitter", emitter},
                          {"kind", discontinuity::curve_kind_name(c.kind)}};
    if (c.kind == discontinuity::CurveKind::kEV || c.kind == discontinuity::CurveKind::kVE ||
        c.kind == discontinuity::CurveKind::kPlane)
      seg["occluder"] = c.occluder;  // the face whose edge, vertex or plane casts it
    if (c.kind == discontinuity::CurveKind::kEEE) {
      seg["emitter_edge"] = c.emitter_edge;
      seg["occluder_edges"] = {{c.occluder, c.edge}, {c.occluder2, c.edge2}};
      seg["curve"] = c.curve;
      // A piece starts a polyline unless it continues the one before.
      if (eee.empty() || eee.back()["curve"] != c.curve)
        eee.push_back({{"curve", c.curve},
                       {"face", c.face},
                       {"emitter", c.emitter},
                       {"emitter_edge", c.emitter_edge},
                       {"occluder_edges", {{c.occluder, c.edge}, {c.occluder2, c.edge2}}},
                       {"degree", c.degree},
                       {"bound", bound},
                       {"points", {{a.x, a.y, a.z}}}});
      eee.back()["points"].push_back({b.x, b.y, b.z});
    }
    segs.push_back(seg);
  }
  nlohmann::json j;
  j["segments"] = segs;
  j["eee_curves"] = eee;
  return j.dump(1) + "\n";
}

std::string face_svg(const scene::Scene& scene, int face,
                     const std::vector<discontinuity::CriticalSegment>& segments,
                     const mesh::Mesh& mesh) {
  const auto& f = scene.faces[face];
  Vec2 lo{INFINITY, INFINITY}, hi{-INFINITY, -INFINITY};
  for (const Vec2& p : f.local) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
  }
  const double size = 800, margin = 20;
  double extent = std::max({hi.x - lo.x, hi.y - lo.y, 1e-300});
  double scale = (size - 2 * margin) / extent;
  // y flipped so the picture shows the face as seen from its front.
  auto X = [&](const Vec2& p) { return margin + (p.x - lo.x) * scale; };
  auto Y = [&](const Vec2& p) { return size - margin - (p.y - lo.y) * scale; };
  std::ostringstream out;
  char buf[256];
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << size << "\" height=\"" << size
      << "\" viewBox=\"0 0 " << size << " " << size << "\">\n"
      << "<title>face " << face << " (" << f.source << ")</title>\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (std::size_t(face) < mesh.face_elements.size()) {
    out << "<g stroke=\"#999\" stroke-width=\"0.6\" fill=\"none\">\n";
    for (int e : mesh.face_elements[face]) {
      const auto& el = mesh.elements[e];
      out << "<polygon points=\"";
      for (int k = 0; k < 3; ++k) {
        const Vec2& p = mesh.vertices[el.v[k]].local;
        std::snprintf(buf, sizeof buf, "%.3f,%.3f ", X(p), Y(p));
        out << buf;
      }
      out << "\"/>\n";
    }
    out << "</g>\n";
  }
  out << "<polygon fill=\"none\" stroke=\"black\" stroke-width=\"2\" points=\"";
  for (const Vec2& p : f.local) {
    std::snprintf(buf, sizeof buf, "%.3f,%.3f ", X(p), Y(p));
    out << buf;
  }
  out << "\"/>\n<g stroke-width=\"1.6\" stroke-linecap=\"round\">\n";
  // EEE polylines (degree 2) in blue, so they stand apart from the planar
  // events' red.
  const char* colour[3] = {"#d0d", "#f80", "#e00"};
  for (const auto& c : segments) {
    if (c.face != face) continue;
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%.3f\" y1=\"%.3f\" x2=\"%.3f\" y2=\"%.3f\" stroke=\"%s\"/>\n", X(c.a),
                  Y(c.a), X(c.b), Y(c.b),
                  c.kind == discontinuity::CurveKind::kEEE ? "#06f" : colour[std::clamp(c.degree, 0, 2)]);
    out << buf;
  }
  out << "</g>\n</svg>\n";
  return out.str();
}

void write_lines(const std::filesystem::path& dir, const scene::Scene& scene,
                 const std::vector<discontinuity::CriticalSegment>& segments,
                 const mesh::Mesh& mesh) {
  std::string json = lines_json(scene, segments);
  std::vector<std::string> svgs;
  for (std::size_t f = 0; f < scene.faces.size(); ++f)
    svgs.push_back(face_svg(scene, int(f), segments, mesh));
  std::filesystem::create_directories(dir);
  write_bytes_atomically(dir / "lines.json", json);
  for (std::size_t f = 0; f < svgs.size(); ++f)
    write_bytes_atomically(dir / ("face_" + std::to_string(f) + ".svg"), svgs[f]);
}

}  // namespace penumbra::output
