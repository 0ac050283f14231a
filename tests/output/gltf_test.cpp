// radiosity.glb read back with tinygltf: the buffer layout is valid, the
// counts are the mesh's, and every vertex has the position of its element
// corner and the values the solution's basis takes there, to the bit of the
// float it is stored as; vertices on a degree-0 curve keep both sides' values.
#include "output/gltf.h"

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "basis/basis.h"
#include "output/field.h"
#include "pipeline/pipeline.h"
#include "support/scenes.h"
#include "support/cli.h"

namespace fs = std::filesystem;

namespace penumbra::output {
namespace {

fs::path scratch(const std::string& name) { return test::scratch("penumbra_gltf_", name); }

using test::lit_floor;

tinygltf::Model read_glb(const fs::path& path) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  EXPECT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path.string())) << err;
  EXPECT_EQ(err, "");
  EXPECT_EQ(warn, "");
  return model;
}

// The floats of a tightly packed FLOAT accessor, after checking that it lies
// inside its buffer view and the view inside the buffer, 4-byte aligned.
std::vector<float> floats_of(const tinygltf::Model& model, int index, int type, std::size_t count) {
  EXPECT_GE(index, 0);
  const auto& a = model.accessors.at(std::size_t(index));
  EXPECT_EQ(a.type, type);
  EXPECT_EQ(a.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  EXPECT_EQ(a.count, count);
  EXPECT_FALSE(a.sparse.isSparse);
  const auto& view = model.bufferViews.at(std::size_t(a.bufferView));
  const auto& buffer = model.buffers.at(std::size_t(view.buffer)).data;
  const std::size_t n = std::size_t(tinygltf::GetNumComponentsInType(std::uint32_t(type)));
  EXPECT_TRUE(view.byteStride == 0 || view.byteStride == 4 * n);
  EXPECT_EQ((view.byteOffset + a.byteOffset) % 4, 0u);
  EXPECT_LE(a.byteOffset + 4 * n * a.count, view.byteLength);
  EXPECT_LE(view.byteOffset + view.byteLength, buffer.size());
  EXPECT_EQ(view.target, TINYGLTF_TARGET_ARRAY_BUFFER);
  std::vector<float> out(n * a.count);
  std::memcpy(out.data(), buffer.data() + view.byteOffset + a.byteOffset, 4 * out.size());
  return out;
}

std::vector<std::uint32_t> indices_of(const tinygltf::Model& model, int index, std::size_t count) {
  const auto& a = model.accessors.at(std::size_t(index));
  EXPECT_EQ(a.type, TINYGLTF_TYPE_SCALAR);
  EXPECT_EQ(a.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
  EXPECT_EQ(a.count, count);
  const auto& view = model.bufferViews.at(std::size_t(a.bufferView));
  const auto& buffer = model.buffers.at(std::size_t(view.buffer)).data;
  EXPECT_EQ((view.byteOffset + a.byteOffset) % 4, 0u);
  EXPECT_LE(a.byteOffset + 4 * a.count, view.byteLength);
  EXPECT_LE(view.byteOffset + view.byteLength, buffer.size());
  EXPECT_EQ(view.target, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  std::vector<std::uint32_t> out(a.count);
  std::memcpy(out.data(), buffer.data() + view.byteOffset + a.byteOffset, 4 * out.size());
  return out;
}

std::uint32_t bits(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, 4);
  return b;
}

struct ReadBack {
  std::vector<float> position, color, radiosity, irradiance;
  std::vector<std::uint32_t> indices;
};

ReadBack read_radiosity_glb(const fs::path& path, std::size_t vertices, std::size_t triangles) {
  tinygltf::Model model = read_glb(path);
  EXPECT_EQ(model.asset.version, "2.0");
  EXPECT_EQ(model.buffers.size(), 1u);
  EXPECT_EQ(model.meshes.size(), 1u);
  EXPECT_EQ(model.scenes.size(), 1u);
  EXPECT_EQ(model.nodes.size(), 1u);
  ReadBack r;
  if (model.meshes.size() != 1 || model.meshes[0].primitives.size() != 1) {
    ADD_FAILURE() << "expected one mesh of one primitive";
    return r;
  }
  const auto& p = model.meshes[0].primitives[0];
  EXPECT_EQ(p.mode, TINYGLTF_MODE_TRIANGLES);
  EXPECT_EQ(p.attributes.size(), 4u);
  for (const char* name : {"POSITION", "COLOR_0", "_RADIOSITY", "_IRRADIANCE"})
    if (!p.attributes.count(name)) {
      ADD_FAILURE() << "no attribute " << name;
      return r;
    }
  r.position = floats_of(model, p.attributes.at("POSITION"), TINYGLTF_TYPE_VEC3, vertices);
  r.color = floats_of(model, p.attributes.at("COLOR_0"), TINYGLTF_TYPE_VEC3, vertices);
  r.radiosity = floats_of(model, p.attributes.at("_RADIOSITY"), TINYGLTF_TYPE_VEC3, vertices);
  r.irradiance = floats_of(model, p.attributes.at("_IRRADIANCE"), TINYGLTF_TYPE_VEC3, vertices);
  r.indices = indices_of(model, p.indices, 3 * triangles);
  for (std::uint32_t i : r.indices) EXPECT_LT(i, vertices);
  // glTF requires POSITION's bounds: those of the stored floats.
  const auto& a = model.accessors[std::size_t(p.attributes.at("POSITION"))];
  EXPECT_EQ(a.minValues.size(), 3u);
  EXPECT_EQ(a.maxValues.size(), 3u);
  for (int c = 0; c < 3 && a.minValues.size() == 3 && a.maxValues.size() == 3; ++c) {
    float lo = INFINITY, hi = -INFINITY;
    for (std::size_t v = 0; v < vertices; ++v) {
      lo = std::min(lo, r.position[3 * v + std::size_t(c)]);
      hi = std::max(hi, r.position[3 * v + std::size_t(c)]);
    }
    EXPECT_EQ(a.minValues[std::size_t(c)], double(lo));
    EXPECT_EQ(a.maxValues[std::size_t(c)], double(hi));
  }
  return r;
}

// Barycentric coordinates of the nodes of a triangle: corners 0, 1, 2, then
// the midpoints of edges 0 -> 1, 1 -> 2, 2 -> 0 (basis/dofs.h's order).
const std::array<std::array<double, 3>, 6> kNodes{
    {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5, 0.5, 0}, {0, 0.5, 0.5}, {0.5, 0, 0.5}}};
// Which nodes the four display triangles of a P2 element join.
const int kSubTriangles[4][3] = {{0, 3, 5}, {3, 1, 4}, {5, 4, 2}, {3, 4, 5}};

// Compares the vertices of triangle t with node n[k] of element e: the node's
// position from the mesh's corners, and B and H from the basis evaluated
// there (the oracle: the basis's own evaluation, not the DOF tables the
// writer reads), each exactly the float nearest to the double.
void expect_nodes(const ReadBack& r, const pipeline::Solution& s, std::size_t t, std::size_t e,
                  const int (&n)[3], double exposure) {
  const auto& el = s.mesh.elements[e];
  const std::vector<Rgb> nodal_irradiance = basis::solves_on_dofs(s.options.basis)
                                                ? s.irradiance
                                                : basis::dof_averages(s.mesh, s.dofs, s.irradiance);
  for (int k = 0; k < 3; ++k) {
    const auto& l = kNodes[std::size_t(n[k])];
    Vec3 p;
    if (n[k] < 3) {
      p = s.mesh.vertices[el.v[std::size_t(n[k])]].position;
    } else {
      const int a = n[k] - 3;
      p = (s.mesh.vertices[el.v[std::size_t(a)]].position +
           s.mesh.vertices[el.v[std::size_t((a + 1) % 3)]].position) *
          0.5;
    }
    basis::Location at{int(e), l};
    const Rgb b = basis::evaluate(s.options.basis, s.dofs, s.radiosity, s.nodal_radiosity, at);
    const Rgb h = basis::evaluate(s.options.basis, s.dofs, s.irradiance, nodal_irradiance, at);
    const std::size_t v = r.indices[3 * t + std::size_t(k)];
    for (int c = 0; c < 3; ++c) {
      const std::size_t i = 3 * v + std::size_t(c);
      ASSERT_EQ(bits(r.position[i]), bits(float(p[c]))) << "triangle " << t << " corner " << k;
      ASSERT_EQ(bits(r.radiosity[i]), bits(float(b[c]))) << "triangle " << t << " corner " << k;
      ASSERT_EQ(bits(r.irradiance[i]), bits(float(h[c]))) << "triangle " << t << " corner " << k;
      // image.png's tone mapping before its sRGB step: exposed and clamped.
      ASSERT_EQ(bits(r.color[i]), bits(float(std::clamp(b[c] * exposure, 0.0, 1.0))))
          << "triangle " << t << " corner " << k;
    }
  }
}

TEST(Gltf, RoundTripsPositionsValuesCountsAndLayoutForEveryBasis) {
  scene::Scene scene = lit_floor();
  pipeline::RunOptions o;
  o.max_edge = 0.25;
  for (auto kind : {basis::Kind::kConstant, basis::Kind::kGouraud, basis::Kind::kLinear,
                    basis::Kind::kQuadratic}) {
    SCOPED_TRACE(basis::kind_name(kind));
    o.basis = kind;
    pipeline::Solution s = pipeline::run(scene, o);
    const fs::path dir = scratch("round_trip");
    const double exposure = auto_exposure(scene, s);
    write_gltf(dir / "r.glb", s, exposure);
    const std::size_t elements = s.mesh.elements.size();
    const bool flat = kind == basis::Kind::kConstant;
    const bool quadratic = kind == basis::Kind::kQuadratic;
    const std::size_t vertices = flat ? 3 * elements : std::size_t(s.dofs.count());
    const std::size_t triangles = quadratic ? 4 * elements : elements;
    ReadBack r = read_radiosity_glb(dir / "r.glb", vertices, triangles);
    ASSERT_EQ(r.indices.size(), 3 * triangles);
    for (std::size_t e = 0; e < elements; ++e) {
      if (quadratic) {
        for (int q = 0; q < 4; ++q)
          expect_nodes(r, s, 4 * e + std::size_t(q), e, kSubTriangles[q], exposure);
      } else {
        const int corners[3] = {0, 1, 2};
        expect_nodes(r, s, e, e, corners, exposure);
      }
      if (testing::Test::HasFatalFailure()) return;
    }
    // Nothing is left beside the target.
    std::size_t files = 0;
    for ([[maybe_unused]] const auto& f : fs::directory_iterator(dir)) ++files;
    EXPECT_EQ(files, 1u);
  }
}

// A box standing on a floor, lit from the side: the floor's contact curve
// along the box's footprint is of degree 0, dark inside and lit outside.
// With linear elements the vertices on it have one DOF per side, and the
// file has a vertex per DOF: two vertices at one position, one dark, one lit.
TEST(Gltf, JumpAcrossADegreeZeroCurveStaysSharp) {
  scene::Scene scene;
  int grey = test::add_material(scene, "grey", Rgb::all(0.6));
  int lamp = test::add_material(scene, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(scene, -2, 2, -2, 2, 0, true, grey, 0);
  test::add_box(scene, {-0.5, -0.5, 0}, {0.5, 0.5, 1}, false, grey, 1);
  test::add_rect_z(scene, 0.5, 1.4, -0.45, 0.45, 2.5, false, lamp, 3);
  pipeline::RunOptions o;
  o.mesh = "discontinuity";
  o.basis = basis::Kind::kLinear;
  o.max_edge = 0.5;
  pipeline::Solution s = pipeline::run(scene, o);
  ASSERT_GT(s.discontinuity.curves.contact_segments, 0u);
  const fs::path dir = scratch("jump");
  write_gltf(dir / "r.glb", s, 1.0);
  ReadBack r =
      read_radiosity_glb(dir / "r.glb", std::size_t(s.dofs.count()), s.mesh.elements.size());
  ASSERT_FALSE(HasFailure());
  // Every element's corners carry the basis's values from its own side.
  const int corners[3] = {0, 1, 2};
  for (std::size_t e = 0; e < s.mesh.elements.size(); ++e) {
    expect_nodes(r, s, e, e, corners, 1.0);
    if (HasFatalFailure()) return;
  }
  // Group the vertices of the floor's triangles by their position's bits:
  // the triangles at z = 0 facing up (the box's bottom, at z = 0 too, faces
  // down; its B is 0 everywhere).
  std::map<std::array<std::uint32_t, 3>, std::set<std::size_t>> at;
  for (std::size_t t = 0; t < r.indices.size() / 3; ++t) {
    const std::uint32_t* v = &r.indices[3 * t];
    auto x = [&](int k) { return double(r.position[3 * v[k]]); };
    auto y = [&](int k) { return double(r.position[3 * v[k] + 1]); };
    bool flat = true;
    for (int k = 0; k < 3; ++k) flat = flat && r.position[3 * v[k] + 2] == 0.0f;
    if (!flat || (x(1) - x(0)) * (y(2) - y(0)) - (y(1) - y(0)) * (x(2) - x(0)) <= 0) continue;
    for (int k = 0; k < 3; ++k)
      at[{bits(r.position[3 * v[k]]), bits(r.position[3 * v[k] + 1]), 0}].insert(v[k]);
  }
  int jumps = 0;
  for (const auto& [p, vs] : at) {
    float dark = INFINITY, lit = 0;
    for (std::size_t v : vs) {
      dark = std::min(dark, r.radiosity[3 * v]);
      lit = std::max(lit, r.radiosity[3 * v]);
    }
    // Under the box every ray is blocked: B is exactly 0 there (as in
    // tests/pipeline/linear_contact_test.cpp); outside, the lamp's direct light
    // on the floor gives B well above 0.1 W/m^2 on the lamp's side.
    if (vs.size() >= 2 && dark == 0.0f && lit > 0.1f) ++jumps;
  }
  // The footprint's edge facing the lamp (x = 0.5) holds several mesh
  // vertices at this max-edge, each with a dark and a lit side.
  EXPECT_GE(jumps, 3);
}

}  // namespace
}  // namespace penumbra::output
