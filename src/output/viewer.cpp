#include "output/viewer.h"

#include <bit>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>

#include "output/display_mesh.h"
#include "output/field.h"
#include "output/image.h"
#include "output/photometric.h"
#include "output/viewer_script.h"
#include "util/atomic_file.h"

namespace penumbra::output {
namespace {
using nlohmann::json;

// The page decodes arrays as typed arrays over the bytes, which are
// little-endian on every machine a browser runs on.
static_assert(std::endian::native == std::endian::little, "the viewer's arrays are little-endian");

std::string base64(const void* data, std::size_t size) {
  static const char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const std::uint32_t a = p[i], b = i + 1 < size ? p[i + 1] : 0, c = i + 2 < size ? p[i + 2] : 0;
    const std::uint32_t w = (a << 16) | (b << 8) | c;
    out += kDigits[(w >> 18) & 63];
    out += kDigits[(w >> 12) & 63];
    out += i + 1 < size ? kDigits[(w >> 6) & 63] : '=';
    out += i + 2 < size ? kDigits[w & 63] : '=';
  }
  return out;
}

template <class T>
std::string base64(const std::vector<T>& v) {
  return base64(v.data(), v.size() * sizeof(T));
}

void push(std::vector<float>& out, const Vec3& p) {
  out.push_back(float(p.x));
  out.push_back(float(p.y));
  out.push_back(float(p.z));
}
void push(std::vector<float>& out, const Rgb& c) {
  for (int k = 0; k < 3; ++k) out.push_back(float(c[k]));
}

json vec_json(const Vec3& v) { return {v.x, v.y, v.z}; }

std::string html_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

std::string title_of(const pipeline::Solution& s) {
  return std::filesystem::path(s.scene_path).filename().string();
}
}  // namespace

std::string viewer_json(const scene::Scene& scene, const pipeline::Solution& s,
                        const ViewerOptions& options) {
  const DisplayMesh d = display_mesh(s);
  const mesh::Mesh& m = s.mesh;
  std::vector<float> position, radiosity, irradiance;
  for (std::size_t v = 0; v < d.position.size(); ++v) {
    push(position, d.position[v]);
    push(radiosity, d.radiosity[v]);
    push(irradiance, d.irradiance[v]);
  }
  std::vector<std::uint32_t> triangles, triangle_face;
  for (std::size_t t = 0; t < d.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) triangles.push_back(std::uint32_t(d.triangles[t][k]));
    triangle_face.push_back(std::uint32_t(d.face[t]));
  }
  // Each element edge once: interior edges are shared by two elements of a
  // face (vertices belong to one face, so faces share none).
  std::vector<float> edges;
  std::map<std::pair<int, int>, bool> seen;
  for (const auto& e : m.elements)
    for (int k = 0; k < 3; ++k) {
      const int a = e.v[k], b = e.v[(k + 1) % 3];
      if (!seen.emplace(std::minmax(a, b), true).second) continue;
      push(edges, m.vertices[a].position);
      push(edges, m.vertices[b].position);
    }
  std::vector<float> critical;
  std::vector<std::uint32_t> degree;
  for (const auto& c : s.critical) {
    const auto& f = scene.faces[c.face].frame;
    push(critical, f.to_world(c.a));
    push(critical, f.to_world(c.b));
    degree.push_back(std::uint32_t(std::max(0, c.degree)));
  }
  const scene::Camera cam = options.camera ? *options.camera : default_camera(scene);
  const Bounds3 b = scene.bounds();
  json j;
  j["format"] = "penumbra-viewer-1";
  j["title"] = title_of(s);
  j["basis"] = basis::kind_name(s.options.basis);
  j["elements"] = m.elements.size();
  j["critical_count"] = s.critical.size();
  j["exposure"] = options.exposure > 0 ? options.exposure : auto_exposure(scene, s);
  j["photometric"] = {{"efficacy_lm_per_w", kLuminousEfficacy},
                      {"weights", {kLuminanceWeights[0], kLuminanceWeights[1], kLuminanceWeights[2]}}};
  j["camera"] = {{"eye", vec_json(cam.eye)},
                 {"look_at", vec_json(cam.look_at)},
                 {"up", vec_json(cam.up)},
                 {"fov", cam.fov_degrees}};
  j["bounds"] = {{"lo", vec_json(b.lo)}, {"hi", vec_json(b.hi)}};
  j["position"] = base64(position);
  j["radiosity"] = base64(radiosity);
  j["irradiance"] = base64(irradiance);
  j["triangles"] = base64(triangles);
  j["triangle_face"] = base64(triangle_face);
  if (s.options.basis == basis::Kind::kQuadratic) {
    std::vector<std::uint32_t> nodes;
    for (const auto& q : s.dofs.node)
      for (int k = 0; k < 6; ++k) nodes.push_back(std::uint32_t(q[k]));
    j["element_nodes"] = base64(nodes);
  }
  j["element_edges"] = base64(edges);
  j["critical"] = base64(critical);
  j["critical_degree"] = base64(degree);
  // Bytes that are not UTF-8 in the scene's name become U+FFFD rather than
  // an exception.
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string viewer_html(const scene::Scene& scene, const pipeline::Solution& s,
                        const ViewerOptions& options) {
  std::string data;
  for (char c : viewer_json(scene, s, options)) {
    // '<' occurs only inside JSON strings, where \u003c is the same
    // character: the element cannot be ended by "</script" in a name.
    if (c == '<') data += "\\u003c";
    else data += c;
  }
  std::string page;
  page.reserve(data.size() + kViewerScriptSize + 1024);
  page += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
          "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
          "<title>Penumbra: ";
  page += html_escape(title_of(s));
  page += "</title>\n</head>\n<body>\n<script id=\"penumbra-solution\" type=\"application/json\">";
  page += data;
  page += "</script>\n<script>\n";
  page.append(kViewerScript, kViewerScriptSize);
  page += "\n</script>\n</body>\n</html>\n";
  return page;
}

void write_viewer(const std::filesystem::path& path, const scene::Scene& scene,
                  const pipeline::Solution& s, const ViewerOptions& options) {
  write_bytes_atomically(path, viewer_html(scene, s, options));
}

}  // namespace penumbra::output
