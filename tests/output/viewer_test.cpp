// The data `penumbra view` writes into its page, decoded here by the test's
// own base64 reader: the display mesh to the bit of its float32 copies, the
// quadratic elements' nodes, each element edge once, the critical curves on
// their faces' planes, and a scene name that cannot break the page's script.
#include "output/viewer.h"

#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "output/display_mesh.h"
#include "pipeline/pipeline.h"
#include "support/scenes.h"

namespace penumbra::output {
namespace {

using test::lit_floor;

std::string unbase64(const std::string& text) {
  auto digit = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  EXPECT_EQ(text.size() % 4, 0u);
  for (std::size_t i = 0; i + 3 < text.size(); i += 4) {
    std::uint32_t w = 0;
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = text[i + k];
      if (c == '=') {
        ++pad;
        w <<= 6;
      } else {
        const int d = digit(c);
        EXPECT_GE(d, 0) << c;
        w = (w << 6) | std::uint32_t(d);
      }
    }
    out += char((w >> 16) & 255);
    if (pad < 2) out += char((w >> 8) & 255);
    if (pad < 1) out += char(w & 255);
  }
  return out;
}

template <class T>
std::vector<T> array_of(const nlohmann::json& j, const char* key) {
  const std::string bytes = unbase64(j.at(key).get<std::string>());
  EXPECT_EQ(bytes.size() % sizeof(T), 0u) << key;
  std::vector<T> v(bytes.size() / sizeof(T));
  std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
  return v;
}

pipeline::Solution solved(const scene::Scene& scene, basis::Kind kind, const std::string& mesh) {
  pipeline::RunOptions o;
  o.basis = kind;
  o.mesh = mesh;
  o.max_edge = 0.3;
  o.transport.direct_only = true;
  return pipeline::run(scene, o);
}

TEST(Viewer, ArraysAreTheDisplayMeshForEveryBasis) {
  const scene::Scene scene = lit_floor();
  for (basis::Kind kind : {basis::Kind::kConstant, basis::Kind::kGouraud, basis::Kind::kLinear,
                           basis::Kind::kQuadratic}) {
    SCOPED_TRACE(basis::kind_name(kind));
    const pipeline::Solution s = solved(scene, kind, "uniform");
    const DisplayMesh d = display_mesh(s);
    const auto j = nlohmann::json::parse(viewer_json(scene, s, {}));
    EXPECT_EQ(j["format"], "penumbra-viewer-1");
    EXPECT_EQ(j["basis"], basis::kind_name(kind));
    EXPECT_GT(j["exposure"].get<double>(), 0);
    // The false colour's units: Radiance's constants (docs/usage.md), typed
    // here rather than read from photometric.h.
    EXPECT_EQ(j["photometric"]["efficacy_lm_per_w"].get<double>(), 179.0);
    EXPECT_EQ(j["photometric"]["weights"], nlohmann::json::parse("[0.265, 0.670, 0.065]"));
    const auto position = array_of<float>(j, "position");
    const auto radiosity = array_of<float>(j, "radiosity");
    const auto irradiance = array_of<float>(j, "irradiance");
    ASSERT_EQ(position.size(), 3 * d.position.size());
    ASSERT_EQ(radiosity.size(), position.size());
    ASSERT_EQ(irradiance.size(), position.size());
    for (std::size_t v = 0; v < d.position.size(); ++v)
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(position[3 * v + k], float(d.position[v][k]));
        EXPECT_EQ(radiosity[3 * v + k], float(d.radiosity[v][k]));
        EXPECT_EQ(irradiance[3 * v + k], float(d.irradiance[v][k]));
      }
    const auto triangles = array_of<std::uint32_t>(j, "triangles");
    const auto face = array_of<std::uint32_t>(j, "triangle_face");
    ASSERT_EQ(triangles.size(), 3 * d.triangles.size());
    ASSERT_EQ(face.size(), d.triangles.size());
    for (std::size_t t = 0; t < d.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) EXPECT_EQ(triangles[3 * t + k], std::uint32_t(d.triangles[t][k]));
      EXPECT_EQ(face[t], std::uint32_t(d.face[t]));
    }
    // P2: the six nodes per element, display vertices (= DOFs) in the
    // order of quadratic_shape; none for the other bases.
    if (kind == basis::Kind::kQuadratic) {
      const auto nodes = array_of<std::uint32_t>(j, "element_nodes");
      ASSERT_EQ(nodes.size(), 6 * s.mesh.elements.size());
      for (std::size_t e = 0; e < s.mesh.elements.size(); ++e)
        for (int k = 0; k < 6; ++k) EXPECT_EQ(nodes[6 * e + k], std::uint32_t(s.dofs.node[e][k]));
    } else {
      EXPECT_FALSE(j.contains("element_nodes"));
    }
    // Every element edge once: each is an edge of some element, and no two
    // segments are the same edge.
    const auto edges = array_of<float>(j, "element_edges");
    ASSERT_EQ(edges.size() % 6, 0u);
    std::set<std::pair<std::array<float, 3>, std::array<float, 3>>> seen;
    for (std::size_t i = 0; i < edges.size(); i += 6) {
      std::array<float, 3> a{edges[i], edges[i + 1], edges[i + 2]}, b{edges[i + 3], edges[i + 4], edges[i + 5]};
      EXPECT_TRUE(seen.insert(std::minmax(a, b)).second) << "edge twice";
    }
    std::set<std::pair<std::array<float, 3>, std::array<float, 3>>> of_elements;
    for (const auto& e : s.mesh.elements)
      for (int k = 0; k < 3; ++k) {
        const Vec3 p = s.mesh.vertices[e.v[k]].position, q = s.mesh.vertices[e.v[(k + 1) % 3]].position;
        std::array<float, 3> a{float(p.x), float(p.y), float(p.z)}, b{float(q.x), float(q.y), float(q.z)};
        of_elements.insert(std::minmax(a, b));
      }
    EXPECT_EQ(seen, of_elements);
  }
}

TEST(Viewer, CriticalCurvesLieOnTheirFaces) {
  const scene::Scene scene = lit_floor();
  const pipeline::Solution s = solved(scene, basis::Kind::kLinear, "discontinuity");
  ASSERT_FALSE(s.critical.empty());
  const auto j = nlohmann::json::parse(viewer_json(scene, s, {}));
  EXPECT_EQ(j["critical_count"].get<std::size_t>(), s.critical.size());
  const auto points = array_of<float>(j, "critical");
  const auto degree = array_of<std::uint32_t>(j, "critical_degree");
  ASSERT_EQ(points.size(), 6 * s.critical.size());
  ASSERT_EQ(degree.size(), s.critical.size());
  for (std::size_t i = 0; i < s.critical.size(); ++i) {
    const auto& c = s.critical[i];
    EXPECT_EQ(degree[i], std::uint32_t(c.degree));
    const auto& frame = scene.faces[c.face].frame;
    for (int end = 0; end < 2; ++end) {
      const Vec3 p{points[6 * i + 3 * end], points[6 * i + 3 * end + 1], points[6 * i + 3 * end + 2]};
      // float32 rounding of coordinates up to 1 m: 1e-7 m.
      EXPECT_LT(std::abs(frame.height(p)), 1e-6);
      const Vec2 q = frame.to_local(p), want = end == 0 ? c.a : c.b;
      EXPECT_LT(length(q - want), 1e-6);
    }
  }
}

// A scene file named to break the page's data element: "<!--<script>" in
// it would put the HTML parser into the script's double-escaped state, where
// the closing tag no longer closes it. The data holds no '<' at all, the
// page exactly its two script elements, and the title is escaped.
TEST(Viewer, SceneNameCannotBreakThePageScript) {
  const scene::Scene scene = lit_floor();
  pipeline::Solution s = solved(scene, basis::Kind::kConstant, "uniform");
  s.scene_path = "/tmp/<!--<script>&.json";
  const std::string page = viewer_html(scene, s, {});
  std::size_t closes = 0;
  for (std::size_t at = page.find("</script"); at != std::string::npos; at = page.find("</script", at + 1))
    ++closes;
  EXPECT_EQ(closes, 2u);
  EXPECT_NE(page.find("<title>Penumbra: &lt;!--&lt;script&gt;&amp;.json</title>"), std::string::npos);
  const std::string open = "<script id=\"penumbra-solution\" type=\"application/json\">";
  const std::size_t begin = page.find(open);
  ASSERT_NE(begin, std::string::npos);
  const std::string data = page.substr(begin + open.size(), page.find("</script>", begin) - begin - open.size());
  EXPECT_EQ(data.find('<'), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(data)["title"], "<!--<script>&.json");
}

}  // namespace
}  // namespace penumbra::output
