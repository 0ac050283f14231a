// glTF scenes, written here with tinygltf (as .gltf with an embedded buffer
// and as .glb), load to the same faces, bit for bit, as the JSON scene
// with the same polygons written out by hand: node transforms (TRS, matrix,
// nested, mirrored) applied, base colour as reflectance, emissive factor
// times strength as exitance, the camera from its node.
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "scene/scene.h"
#include "util/error.h"
#include "support/cli.h"

namespace fs = std::filesystem;

namespace penumbra::scene {
namespace {

fs::path scratch(const std::string& name) { return test::scratch("penumbra_gltf_scene_", name); }

// Appends float positions and 16-bit indices as a primitive's accessors.
tinygltf::Primitive add_primitive(tinygltf::Model& m, const std::vector<float>& xyz,
                                  const std::vector<std::uint16_t>& indices, int material) {
  if (m.buffers.empty()) m.buffers.emplace_back();
  auto& data = m.buffers[0].data;
  auto view = [&](const void* p, std::size_t bytes, int target) {
    while (data.size() % 4) data.push_back(0);
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = data.size();
    v.byteLength = bytes;
    v.target = target;
    data.insert(data.end(), static_cast<const unsigned char*>(p),
                static_cast<const unsigned char*>(p) + bytes);
    m.bufferViews.push_back(v);
    return int(m.bufferViews.size()) - 1;
  };
  tinygltf::Accessor pos;
  pos.bufferView = view(xyz.data(), 4 * xyz.size(), TINYGLTF_TARGET_ARRAY_BUFFER);
  pos.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  pos.type = TINYGLTF_TYPE_VEC3;
  pos.count = xyz.size() / 3;
  pos.minValues = {-10, -10, -10};
  pos.maxValues = {10, 10, 10};
  m.accessors.push_back(pos);
  tinygltf::Accessor idx;
  idx.bufferView = view(indices.data(), 2 * indices.size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  idx.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
  idx.type = TINYGLTF_TYPE_SCALAR;
  idx.count = indices.size();
  m.accessors.push_back(idx);
  tinygltf::Primitive p;
  p.attributes["POSITION"] = int(m.accessors.size()) - 2;
  p.indices = int(m.accessors.size()) - 1;
  p.material = material;
  p.mode = TINYGLTF_MODE_TRIANGLES;
  return p;
}

tinygltf::Material material(const std::string& name, std::vector<double> base,
                            std::vector<double> emissive = {0, 0, 0}, double strength = 0) {
  tinygltf::Material m;
  m.name = name;
  m.pbrMetallicRoughness.baseColorFactor = base;
  m.emissiveFactor = emissive;
  if (strength > 0) {
    tinygltf::Value::Object ext;
    ext["emissiveStrength"] = tinygltf::Value(strength);
    m.extensions["KHR_materials_emissive_strength"] = tinygltf::Value(ext);
  }
  return m;
}

// A floor, a lamp hanging in a group, and a mirrored copy of the floor's
// quad, all with transforms that are exact in binary, so that the JSON
// scene below can give the same coordinates.
tinygltf::Model room() {
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.extensionsUsed = {"KHR_materials_emissive_strength"};
  m.materials.push_back(material("white", {0.75, 0.75, 0.75, 1}));
  // Exitance (40, 30, 10) W/m^2: factor (1, 0.75, 0.25) times strength 40.
  m.materials.push_back(material("lamp", {0.78, 0.78, 0.78, 1}, {1, 0.75, 0.25}, 40));
  // The unit square facing +z, as two counter-clockwise triangles.
  tinygltf::Mesh quad;
  quad.name = "quad";
  quad.primitives.push_back(
      add_primitive(m, {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, {0, 1, 2, 0, 2, 3}, 0));
  m.meshes.push_back(quad);
  // A 0.5 m square facing -z.
  tinygltf::Mesh lamp;
  lamp.name = "lamp";
  lamp.primitives.push_back(
      add_primitive(m, {0, 0, 0, 0, 0.5f, 0, 0.5f, 0.5f, 0, 0.5f, 0, 0}, {0, 1, 2, 0, 2, 3}, 1));
  m.meshes.push_back(lamp);

  tinygltf::Node floor;  // scaled by 2, turned 180 degrees about z, moved
  floor.name = "floor";
  floor.mesh = 0;
  floor.scale = {2, 2, 1};
  floor.rotation = {0, 0, 1, 0};
  floor.translation = {0.5, 0, -1};
  tinygltf::Node group;  // moves its child
  group.name = "group";
  group.translation = {0.25, 0.25, 0};
  group.children = {2};
  tinygltf::Node light;  // a column-major matrix: up by 1
  light.name = "light";
  light.mesh = 1;
  light.matrix = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1};
  tinygltf::Node mirror;  // x mirrored: its triangles turn clockwise, then are turned back
  mirror.name = "mirror";
  mirror.mesh = 0;
  mirror.scale = {-1, 1, 1};
  mirror.translation = {5, 0, 0};
  tinygltf::Node eye;
  eye.name = "eye";
  eye.camera = 0;
  eye.translation = {0, 0, 5};
  m.nodes = {floor, group, light, mirror, eye};
  tinygltf::Camera camera;
  camera.type = "perspective";
  camera.perspective.yfov = 0.5;
  camera.perspective.znear = 0.1;
  m.cameras.push_back(camera);
  tinygltf::Scene s;
  s.nodes = {0, 1, 3, 4};
  m.scenes.push_back(s);
  m.defaultScene = 0;
  return m;
}

// The same room by hand, as quads (the loader merges each glTF quad's two
// triangles back into one polygon, and canonical faces are the same bits
// whichever way a polygon is split or where its vertex list starts).
const char* kRoomJson = R"({
  "materials": {
    "white": {"reflectance": [0.75, 0.75, 0.75]},
    "lamp": {"reflectance": [0.78, 0.78, 0.78], "exitance": [40, 30, 10]}
  },
  "polygons": [
    {"vertices": [[0.5, 0, -1], [-1.5, 0, -1], [-1.5, -2, -1], [0.5, -2, -1]], "material": "white", "object": "floor"},
    {"vertices": [[0.25, 0.25, 1], [0.25, 0.75, 1], [0.75, 0.75, 1], [0.75, 0.25, 1]], "material": "lamp", "object": "light"},
    {"vertices": [[5, 0, 0], [5, 1, 0], [4, 1, 0], [4, 0, 0]], "material": "white", "object": "mirror"}
  ],
  "camera": {"eye": [0, 0, 5], "look_at": [0, 0, 4], "up": [0, 1, 0], "fov": 28.64788975654116}
})";

void write_gltf(const tinygltf::Model& m, const fs::path& path, bool binary) {
  tinygltf::TinyGLTF writer;
  ASSERT_TRUE(writer.WriteGltfSceneToFile(&m, path.string(), true, true, !binary, binary));
}

void expect_same_scene(const Scene& a, const Scene& b) {
  ASSERT_EQ(a.faces.size(), b.faces.size());
  for (std::size_t f = 0; f < a.faces.size(); ++f) {
    SCOPED_TRACE("face " + std::to_string(f));
    EXPECT_EQ(a.faces[f].vertices, b.faces[f].vertices);
    EXPECT_EQ(a.faces[f].normal, b.faces[f].normal);
    EXPECT_EQ(a.faces[f].area, b.faces[f].area);
    EXPECT_EQ(a.object_names[std::size_t(a.faces[f].object)],
              b.object_names[std::size_t(b.faces[f].object)]);
    const Material& ma = a.material_of(int(f));
    const Material& mb = b.material_of(int(f));
    EXPECT_EQ(ma.name, mb.name);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(ma.reflectance[c], mb.reflectance[c]);
      EXPECT_EQ(ma.exitance[c], mb.exitance[c]);
    }
  }
  ASSERT_TRUE(a.camera && b.camera);
  EXPECT_EQ(a.camera->eye, b.camera->eye);
  EXPECT_EQ(a.camera->look_at, b.camera->look_at);
  EXPECT_EQ(a.camera->up, b.camera->up);
  // 0.5 rad in degrees, by the loader and as written in the JSON (17
  // digits): the same double or its neighbour.
  EXPECT_NEAR(a.camera->fov_degrees, b.camera->fov_degrees, 1e-14);
}

TEST(SceneGltf, LoadsToTheSameFacesAsTheEquivalentJsonScene) {
  const fs::path dir = scratch("room");
  std::ofstream(dir / "room.json") << kRoomJson;
  const Scene expected = load_scene((dir / "room.json").string());
  ASSERT_EQ(expected.faces.size(), 3u);
  const tinygltf::Model m = room();
  for (bool binary : {false, true}) {
    SCOPED_TRACE(binary ? "glb" : "gltf");
    const fs::path path = dir / (binary ? "room.glb" : "room.gltf");
    write_gltf(m, path, binary);
    const Scene loaded = load_scene(path.string());
    expect_same_scene(loaded, expected);
    // The floor faces up, the lamp down, and the mirrored quad still up.
    EXPECT_EQ(loaded.faces[0].normal, Vec3(0, 0, 1));
    EXPECT_EQ(loaded.faces[1].normal, Vec3(0, 0, -1));
    EXPECT_EQ(loaded.faces[2].normal, Vec3(0, 0, 1));
    EXPECT_TRUE(loaded.faces[2].source.find("triangle 0 (mesh 'quad' of node 3 'mirror')") !=
                std::string::npos)
        << loaded.faces[2].source;
    for (const auto& w : loaded.warnings) ADD_FAILURE() << "warning: " << w;
  }
}

// A rotation by a quaternion that is not exact in binary: 90 degrees about
// x takes (x, y, 0) to (x, 0, y) and the normal +z to -y.
TEST(SceneGltf, QuaternionRotatesAsItsMatrix) {
  tinygltf::Model m = room();
  m.nodes[0].scale.clear();
  m.nodes[0].translation.clear();
  const double h = std::sqrt(0.5);
  m.nodes[0].rotation = {h, 0, 0, h};
  const fs::path dir = scratch("quaternion");
  write_gltf(m, dir / "r.gltf", false);
  const Scene s = load_scene((dir / "r.gltf").string());
  const Face& f = s.faces[0];
  ASSERT_EQ(f.vertices.size(), 4u);
  // The rotation matrix's entries are sums of products of sqrt(1/2) rounded
  // to doubles: within a few 1e-16 of 0 and 1, on coordinates of at most 1.
  const double tolerance = 1e-15;
  for (const Vec3& v : f.vertices) {
    EXPECT_NEAR(v.y, 0, tolerance);
    EXPECT_TRUE(std::abs(v.x) < tolerance || std::abs(v.x - 1) < tolerance) << v;
    EXPECT_TRUE(std::abs(v.z) < tolerance || std::abs(v.z - 1) < tolerance) << v;
  }
  EXPECT_NEAR(f.normal.y, -1, tolerance);
  EXPECT_NEAR(f.area, 1, tolerance);
}

TEST(SceneGltf, UnusedMeshesTexturesAndOtherExtensionsWarn) {
  tinygltf::Model m = room();
  m.scenes[0].nodes = {0, 1, 4};  // the mirror's node is not in the scene, the quad still is
  tinygltf::Mesh orphan = m.meshes[0];
  m.meshes.push_back(orphan);
  m.materials[0].doubleSided = true;
  m.extensionsUsed.push_back("KHR_materials_clearcoat");
  const fs::path dir = scratch("warnings");
  write_gltf(m, dir / "w.glb", true);
  const Scene s = load_scene((dir / "w.glb").string());
  EXPECT_EQ(s.faces.size(), 2u);
  std::string all;
  for (const auto& w : s.warnings) all += w + "\n";
  EXPECT_NE(all.find("1 of 3 meshes are in no node of the scene"), std::string::npos) << all;
  EXPECT_NE(all.find("doubleSided ignored"), std::string::npos) << all;
  EXPECT_NE(all.find("extension 'KHR_materials_clearcoat' ignored"), std::string::npos) << all;
}

std::string load_error(const fs::path& path) {
  try {
    load_scene(path.string());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Damage that data files cannot show as easily: each names the file, the
// place and the rule.
TEST(SceneGltf, RequiredExtensionsAndBadReferencesAreInputErrors) {
  const fs::path dir = scratch("errors");
  struct Case {
    const char* name;
    void (*damage)(tinygltf::Model&);
    const char* expected;
  };
  const Case cases[] = {
      {"required",
       [](tinygltf::Model& m) { m.extensionsRequired = {"KHR_draco_mesh_compression"}; },
       ": the file requires glTF extension 'KHR_draco_mesh_compression'"},
      {"node", [](tinygltf::Model& m) { m.scenes[0].nodes.push_back(9); },
       ": scenes[0].nodes: node index 9 out of range (5 nodes)"},
      {"mesh", [](tinygltf::Model& m) { m.nodes[0].mesh = 7; },
       ": nodes[0].mesh: mesh index 7 out of range (2 meshes)"},
      {"material", [](tinygltf::Model& m) { m.meshes[1].primitives[0].material = 5; },
       ": meshes[1].primitives[0].material: mesh 'lamp' of node 2 'light', primitive 0: material "
       "index 5 out of range (2 materials)"},
      {"accessor",
       [](tinygltf::Model& m) { m.meshes[0].primitives[0].attributes["POSITION"] = 40; },
       ": meshes[0].primitives[0].attributes.POSITION: mesh 'quad' of node 0 'floor', primitive "
       "0: POSITION: accessor index 40 out of range"},
      {"view", [](tinygltf::Model& m) { m.bufferViews[0].byteLength = 1000; },
       "POSITION: buffer view 0 (bytes 0 + 1000) runs past its buffer"},
      {"quaternion",
       [](tinygltf::Model& m) {
         m.nodes[0].rotation = {0, 0, 2, 0};
       },
       ": nodes[0].rotation: rotation quaternion of length 2.000000 (rule: a unit quaternion)"},
      {"indices", [](tinygltf::Model& m) { m.accessors[1].count = 5; },
       ": meshes[0].primitives[0].indices: mesh 'quad' of node 0 'floor', primitive 0: 5 "
       "vertices (rule: TRIANGLES take a multiple of 3)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    tinygltf::Model m = room();
    c.damage(m);
    const fs::path path = dir / (std::string(c.name) + ".glb");
    write_gltf(m, path, true);
    const std::string message = load_error(path);
    EXPECT_EQ(message.rfind(path.string(), 0), 0u) << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace penumbra::scene
