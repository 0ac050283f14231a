#include "output/gltf.h"

#include <tiny_gltf.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "output/display_mesh.h"
#include "output/field.h"
#include "util/atomic_file.h"

namespace penumbra::output {
namespace {

// Appends a tightly packed array of floats or 32-bit indices to the one
// buffer as its own buffer view (4-byte aligned, as every component here is
// 4 bytes) and an accessor over it; returns the accessor's index.
int add_accessor(tinygltf::Model& model, const void* data, std::size_t bytes, std::size_t count,
                 int type, int component_type, int target) {
  auto& buffer = model.buffers[0].data;
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buffer.size();
  view.byteLength = bytes;
  view.target = target;
  buffer.insert(buffer.end(), static_cast<const unsigned char*>(data),
                static_cast<const unsigned char*>(data) + bytes);
  model.bufferViews.push_back(view);
  tinygltf::Accessor accessor;
  accessor.bufferView = int(model.bufferViews.size()) - 1;
  accessor.byteOffset = 0;
  accessor.componentType = component_type;
  accessor.count = count;
  accessor.type = type;
  model.accessors.push_back(accessor);
  return int(model.accessors.size()) - 1;
}

int add_vec3(tinygltf::Model& model, const std::vector<float>& xyz) {
  return add_accessor(model, xyz.data(), xyz.size() * sizeof(float), xyz.size() / 3,
                      TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT,
                      TINYGLTF_TARGET_ARRAY_BUFFER);
}

std::vector<float> floats(const std::vector<Rgb>& values, double scale, bool display) {
  std::vector<float> out;
  out.reserve(3 * values.size());
  for (const Rgb& v : values)
    for (int c = 0; c < 3; ++c) out.push_back(float(display ? display_linear(v[c] * scale) : v[c]));
  return out;
}

}  // namespace

void write_gltf(const std::filesystem::path& path, const pipeline::Solution& s, double exposure) {
  const DisplayMesh d = display_mesh(s);
  // A GLB's lengths are 32-bit: the binary chunk must stay below 4 GiB.
  const double bytes = 48.0 * double(d.position.size()) + 12.0 * double(d.triangles.size());
  if (bytes > double(std::numeric_limits<std::uint32_t>::max()) - 1e6)
    throw std::runtime_error(path.string() + ": the mesh (" + std::to_string(d.position.size()) +
                             " vertices) is too large for a GLB file (4 GiB)");

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "Penumbra";
  model.buffers.emplace_back();

  std::vector<float> position;
  position.reserve(3 * d.position.size());
  std::vector<double> lo(3, std::numeric_limits<double>::infinity()),
      hi(3, -std::numeric_limits<double>::infinity());
  for (const Vec3& p : d.position)
    for (int c = 0; c < 3; ++c) {
      const float x = float(p[c]);
      position.push_back(x);
      lo[c] = std::min(lo[c], double(x));
      hi[c] = std::max(hi[c], double(x));
    }
  std::vector<std::uint32_t> indices;
  indices.reserve(3 * d.triangles.size());
  for (const auto& t : d.triangles)
    for (int k = 0; k < 3; ++k) indices.push_back(std::uint32_t(t[k]));

  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] = add_vec3(model, position);
  // glTF requires the bounds of POSITION (of the floats as stored).
  if (!d.position.empty()) {
    model.accessors.back().minValues = lo;
    model.accessors.back().maxValues = hi;
  }
  primitive.attributes["COLOR_0"] = add_vec3(model, floats(d.radiosity, exposure, true));
  primitive.attributes["_RADIOSITY"] = add_vec3(model, floats(d.radiosity, 1, false));
  primitive.attributes["_IRRADIANCE"] = add_vec3(model, floats(d.irradiance, 1, false));
  primitive.indices =
      add_accessor(model, indices.data(), indices.size() * sizeof(std::uint32_t), indices.size(),
                   TINYGLTF_TYPE_SCALAR, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                   TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);

  tinygltf::Mesh mesh;
  mesh.name = "radiosity";
  mesh.primitives.push_back(primitive);
  model.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = "radiosity";
  model.nodes.push_back(node);
  tinygltf::Scene gltf_scene;
  // Not the scene's path: glTF's JSON must be UTF-8, and a path need not be.
  gltf_scene.name = "radiosity";
  gltf_scene.nodes.push_back(0);
  model.scenes.push_back(gltf_scene);
  model.defaultScene = 0;

  write_file_atomically(path, [&](std::ostream& out) {
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, out, false, true))
      throw std::runtime_error(path.string() + ": glTF encoding failed");
  });
}

}  // namespace penumbra::output
