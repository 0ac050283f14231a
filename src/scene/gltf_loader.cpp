// glTF 2.0 scenes (.gltf with its buffers, or .glb), parsed by tinygltf
// (docs/scene-format.md, "glTF"). What Penumbra takes from a file: the
// triangles of every mesh the default scene's nodes reach, each node's
// transform applied; per material the base colour factor as reflectance and
// the emissive factor times KHR_materials_emissive_strength as exitance in
// W/m^2; the first perspective camera. The accessors are read here, with
// every offset, stride and index checked against its buffer, so a damaged
// file is an InputError naming the mesh, primitive or accessor and the rule,
// never a read out of bounds.
#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <set>

#include "scene/loaders.h"
#include "util/error.h"

namespace penumbra::scene {
namespace {

// An affine transform, column-major as glTF writes it: m[4 * column + row].
using Matrix = std::array<double, 16>;

constexpr Matrix kIdentity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

Matrix multiply(const Matrix& a, const Matrix& b) {
  Matrix c{};
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[4 * k + row] * b[4 * col + k];
      c[4 * col + row] = s;
    }
  return c;
}

Vec3 transform_point(const Matrix& m, const Vec3& p) {
  return {m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12],
          m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13],
          m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]};
}

Vec3 transform_direction(const Matrix& m, const Vec3& d) {
  return {m[0] * d.x + m[4] * d.y + m[8] * d.z, m[1] * d.x + m[5] * d.y + m[9] * d.z,
          m[2] * d.x + m[6] * d.y + m[10] * d.z};
}

// Of the upper 3 x 3 part: negative for a mirroring transform, which turns
// counter-clockwise triangles clockwise (glTF: the front face is then the
// clockwise one).
double determinant(const Matrix& m) {
  return m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) +
         m[8] * (m[1] * m[6] - m[5] * m[2]);
}

std::string quoted_name(const std::string& name) { return name.empty() ? "" : " '" + name + "'"; }

std::string type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return "SCALAR";
    case TINYGLTF_TYPE_VEC2:
      return "VEC2";
    case TINYGLTF_TYPE_VEC3:
      return "VEC3";
    case TINYGLTF_TYPE_VEC4:
      return "VEC4";
    case TINYGLTF_TYPE_MAT2:
      return "MAT2";
    case TINYGLTF_TYPE_MAT3:
      return "MAT3";
    case TINYGLTF_TYPE_MAT4:
      return "MAT4";
  }
  return "unknown (" + std::to_string(type) + ")";
}

std::string component_type_name(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
      return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT:
      return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_INT:
      return "INT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return "FLOAT";
    case TINYGLTF_COMPONENT_TYPE_DOUBLE:
      return "DOUBLE";
  }
  return "unknown (" + std::to_string(type) + ")";
}

class GltfSceneReader {
 public:
  GltfSceneReader(const std::string& path, const tinygltf::Model& model, Scene& scene)
      : file(path), model(model), scene(scene) {}

  void read() {
    check_extensions();
    read_materials();
    std::vector<int> roots;
    if (!model.scenes.empty()) {
      const int chosen = model.defaultScene >= 0 ? model.defaultScene : 0;
      if (std::size_t(chosen) >= model.scenes.size())
        throw InputError(where("scene"), "default scene " + std::to_string(chosen) +
                                             " out of range (" +
                                             std::to_string(model.scenes.size()) + " scenes)");
      roots = model.scenes[std::size_t(chosen)].nodes;
      scene_where = "scenes[" + std::to_string(chosen) + "].nodes";
    } else {
      // No scene: glTF leaves what to show to the application; take every
      // node that is no other node's child.
      std::vector<bool> child(model.nodes.size(), false);
      for (const auto& n : model.nodes)
        for (int c : n.children)
          if (c >= 0 && std::size_t(c) < child.size()) child[std::size_t(c)] = true;
      for (std::size_t n = 0; n < model.nodes.size(); ++n)
        if (!child[n]) roots.push_back(int(n));
      scene_where = "nodes";
    }
    std::vector<bool> on_path(model.nodes.size(), false);
    for (int n : roots) read_node(n, kIdentity, scene_where, on_path);
    if (model.meshes.size() > 0 && meshes_reached.size() < model.meshes.size())
      scene.warnings.push_back(
          file + ": " + std::to_string(model.meshes.size() - meshes_reached.size()) + " of " +
          std::to_string(model.meshes.size()) + " meshes are in no node of the scene (ignored)");
  }

 private:
  std::string where(const std::string& key_path) const {
    return key_path.empty() ? file : file + ": " + key_path;
  }

  void check_extensions() {
    for (const auto& e : model.extensionsRequired)
      if (e != "KHR_materials_emissive_strength")
        throw InputError(file, "the file requires glTF extension '" + e +
                                   "', which Penumbra does not read (rule: only "
                                   "KHR_materials_emissive_strength may be required)");
    for (const auto& e : model.extensionsUsed)
      if (e != "KHR_materials_emissive_strength")
        scene.warnings.push_back(file + ": glTF extension '" + e + "' ignored");
  }

  void read_materials() {
    std::set<std::string> names;
    for (const auto& existing : scene.materials) names.insert(existing.name);
    material_base = int(scene.materials.size());
    for (std::size_t i = 0; i < model.materials.size(); ++i) {
      const tinygltf::Material& g = model.materials[i];
      const std::string key_path = "materials[" + std::to_string(i) + "]";
      Material m;
      // Names need not be unique in glTF; they are in a scene.
      m.name = g.name.empty() ? key_path : g.name;
      if (names.count(m.name)) m.name += " (" + key_path + ")";
      names.insert(m.name);
      const auto& base = g.pbrMetallicRoughness.baseColorFactor;
      const std::string base_path = key_path + ".pbrMetallicRoughness.baseColorFactor";
      if (base.size() != 4)
        throw InputError(where(base_path),
                         "expected 4 numbers, found " + std::to_string(base.size()));
      m.reflectance = {base[0], base[1], base[2]};
      const auto& emissive = g.emissiveFactor;
      std::string exitance_path = key_path + ".emissiveFactor";
      if (emissive.size() != 3)
        throw InputError(where(exitance_path),
                         "expected 3 numbers, found " + std::to_string(emissive.size()));
      double strength = 1;
      auto ext = g.extensions.find("KHR_materials_emissive_strength");
      if (ext != g.extensions.end()) {
        const std::string strength_path =
            key_path + ".extensions.KHR_materials_emissive_strength.emissiveStrength";
        if (!ext->second.IsObject() || !ext->second.Has("emissiveStrength") ||
            !ext->second.Get("emissiveStrength").IsNumber())
          throw InputError(where(strength_path), "expected a number");
        strength = ext->second.Get("emissiveStrength").GetNumberAsDouble();
        exitance_path += " x " + strength_path;
      }
      m.exitance = {emissive[0] * strength, emissive[1] * strength, emissive[2] * strength};
      validate_material(m, where(base_path), where(exitance_path), scene.warnings);
      if (g.pbrMetallicRoughness.baseColorTexture.index >= 0 || g.emissiveTexture.index >= 0)
        scene.warnings.push_back(where(key_path) + ": material '" + m.name +
                                 "': textures ignored (reflectance and exitance are the "
                                 "factors alone)");
      if (g.doubleSided)
        scene.warnings.push_back(where(key_path) + ": material '" + m.name +
                                 "': doubleSided ignored (faces reflect and emit on their "
                                 "front, counter-clockwise side only)");
      scene.materials.push_back(m);
    }
  }

  Matrix local_transform(const tinygltf::Node& n, const std::string& key_path) const {
    if (!n.matrix.empty()) {
      if (n.matrix.size() != 16)
        throw InputError(where(key_path + ".matrix"), "expected 16 numbers");
      Matrix m;
      std::copy(n.matrix.begin(), n.matrix.end(), m.begin());
      return m;
    }
    Matrix t = kIdentity, r = kIdentity, s = kIdentity;
    if (!n.translation.empty()) {
      if (n.translation.size() != 3)
        throw InputError(where(key_path + ".translation"), "expected 3 numbers");
      t[12] = n.translation[0];
      t[13] = n.translation[1];
      t[14] = n.translation[2];
    }
    if (!n.rotation.empty()) {
      if (n.rotation.size() != 4)
        throw InputError(where(key_path + ".rotation"), "expected 4 numbers (a quaternion)");
      double x = n.rotation[0], y = n.rotation[1], z = n.rotation[2], w = n.rotation[3];
      // glTF requires a unit quaternion. One written with a few digits (0.7071)
      // is off by about 1e-5: normalized; one off by more than 1e-3 is not a
      // rotation someone meant.
      const double norm = std::sqrt(x * x + y * y + z * z + w * w);
      if (!(std::abs(norm - 1) <= 1e-3))
        throw InputError(
            where(key_path + ".rotation"),
            "rotation quaternion of length " + std::to_string(norm) + " (rule: a unit quaternion)");
      x /= norm;
      y /= norm;
      z /= norm;
      w /= norm;
      r = {1 - 2 * (y * y + z * z),
           2 * (x * y + z * w),
           2 * (x * z - y * w),
           0,
           2 * (x * y - z * w),
           1 - 2 * (x * x + z * z),
           2 * (y * z + x * w),
           0,
           2 * (x * z + y * w),
           2 * (y * z - x * w),
           1 - 2 * (x * x + y * y),
           0,
           0,
           0,
           0,
           1};
    }
    if (!n.scale.empty()) {
      if (n.scale.size() != 3) throw InputError(where(key_path + ".scale"), "expected 3 numbers");
      s[0] = n.scale[0];
      s[5] = n.scale[1];
      s[10] = n.scale[2];
    }
    return multiply(t, multiply(r, s));
  }

  void read_node(int index, const Matrix& parent, const std::string& reference,
                 std::vector<bool>& on_path) {
    if (index < 0 || std::size_t(index) >= model.nodes.size())
      throw InputError(where(reference), "node index " + std::to_string(index) + " out of range (" +
                                             std::to_string(model.nodes.size()) + " nodes)");
    if (on_path[std::size_t(index)])
      throw InputError(where(reference), "node " + std::to_string(index) +
                                             " is its own ancestor (rule: the nodes form trees)");
    on_path[std::size_t(index)] = true;
    const tinygltf::Node& n = model.nodes[std::size_t(index)];
    const std::string key_path = "nodes[" + std::to_string(index) + "]";
    const Matrix m = multiply(parent, local_transform(n, key_path));
    if (n.mesh >= 0) read_mesh(n, index, m, key_path);
    if (n.camera >= 0) read_camera(n, m, key_path);
    if (n.skin >= 0)
      scene.warnings.push_back(where(key_path) + ": skin ignored (the mesh is read at rest)");
    for (std::size_t c = 0; c < n.children.size(); ++c)
      read_node(n.children[c], m, key_path + ".children[" + std::to_string(c) + "]", on_path);
    on_path[std::size_t(index)] = false;
  }

  void read_camera(const tinygltf::Node& n, const Matrix& m, const std::string& key_path) {
    if (std::size_t(n.camera) >= model.cameras.size())
      throw InputError(where(key_path + ".camera"),
                       "camera index " + std::to_string(n.camera) + " out of range");
    const tinygltf::Camera& c = model.cameras[std::size_t(n.camera)];
    if (scene.camera) return;  // the first camera of the scene is the view
    if (c.type != "perspective") {
      scene.warnings.push_back(where(key_path) + ": " + c.type + " camera ignored");
      return;
    }
    // A glTF camera looks down its local -z with +y up.
    Camera camera;
    camera.eye = transform_point(m, {0, 0, 0});
    camera.look_at = camera.eye + transform_direction(m, {0, 0, -1});
    camera.up = transform_direction(m, {0, 1, 0});
    camera.fov_degrees = c.perspective.yfov * 180 / 3.14159265358979323846;
    validate_camera(camera, where("cameras[" + std::to_string(n.camera) + "]"));
    scene.camera = camera;
  }

  // The components of accessor `index` as doubles (count x components),
  // checked: type, component types, bounds within its buffer view and buffer.
  std::vector<double> read_accessor(int index, const std::string& reference,
                                    const std::string& what, int type,
                                    std::initializer_list<int> component_types) const {
    if (index < 0 || std::size_t(index) >= model.accessors.size())
      throw InputError(where(reference),
                       what + ": accessor index " + std::to_string(index) + " out of range (" +
                           std::to_string(model.accessors.size()) + " accessors)");
    const tinygltf::Accessor& a = model.accessors[std::size_t(index)];
    const std::string a_where = where(reference) + " = accessors[" + std::to_string(index) + "]";
    const int components = tinygltf::GetNumComponentsInType(std::uint32_t(a.type));
    if (a.type != type)
      throw InputError(
          a_where, what + " has type " + type_name(a.type) + " (rule: " + type_name(type) + ")");
    if (std::find(component_types.begin(), component_types.end(), a.componentType) ==
        component_types.end()) {
      std::string allowed;
      for (int t : component_types)
        allowed += (allowed.empty() ? "" : " or ") + component_type_name(t);
      throw InputError(a_where, what + " has component type " +
                                    component_type_name(a.componentType) + " (rule: " + allowed +
                                    ")");
    }
    if (a.sparse.isSparse)
      throw InputError(a_where, what + " is a sparse accessor, which Penumbra does not read");
    if (a.bufferView < 0 || std::size_t(a.bufferView) >= model.bufferViews.size())
      throw InputError(a_where, what + ": buffer view " + std::to_string(a.bufferView) +
                                    " out of range (rule: an accessor has a buffer view)");
    const tinygltf::BufferView& view = model.bufferViews[std::size_t(a.bufferView)];
    if (view.buffer < 0 || std::size_t(view.buffer) >= model.buffers.size())
      throw InputError(a_where, what + ": buffer " + std::to_string(view.buffer) + " out of range");
    const auto& buffer = model.buffers[std::size_t(view.buffer)].data;
    const std::size_t size =
        std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(a.componentType)));
    const int stride_or_error = a.ByteStride(view);
    if (stride_or_error <= 0)
      throw InputError(a_where, what + ": byte stride " + std::to_string(view.byteStride) +
                                    " is not a multiple of the component size");
    const std::size_t stride = std::size_t(stride_or_error);
    const std::size_t element = size * std::size_t(components);
    // In bytes from the start of the buffer view; every term is checked
    // before it is added, so nothing wraps around.
    if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset)
      throw InputError(a_where, what + ": buffer view " + std::to_string(a.bufferView) +
                                    " (bytes " + std::to_string(view.byteOffset) + " + " +
                                    std::to_string(view.byteLength) + ") runs past its buffer (" +
                                    std::to_string(buffer.size()) + " bytes)");
    if (a.count > 0 && (stride < element || a.byteOffset > view.byteLength ||
                        a.count - 1 > (view.byteLength - a.byteOffset) / stride ||
                        (a.count - 1) * stride + element > view.byteLength - a.byteOffset))
      throw InputError(a_where, what + ": " + std::to_string(a.count) + " elements from byte " +
                                    std::to_string(a.byteOffset) + " run past buffer view " +
                                    std::to_string(a.bufferView) + " (" +
                                    std::to_string(view.byteLength) + " bytes)");
    const unsigned char* base = buffer.data() + view.byteOffset + a.byteOffset;
    std::vector<double> out;
    out.reserve(a.count * std::size_t(components));
    for (std::size_t i = 0; i < a.count; ++i)
      for (int c = 0; c < components; ++c) {
        const unsigned char* p = base + i * stride + std::size_t(c) * size;
        switch (a.componentType) {
          case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float v;
            std::memcpy(&v, p, 4);
            out.push_back(v);
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            out.push_back(*p);
            break;
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            std::uint16_t v;
            std::memcpy(&v, p, 2);
            out.push_back(v);
            break;
          }
          default: {
            std::uint32_t v;
            std::memcpy(&v, p, 4);
            out.push_back(v);
          }
        }
      }
    return out;
  }

  void read_mesh(const tinygltf::Node& n, int node_index, const Matrix& m,
                 const std::string& node_path) {
    if (std::size_t(n.mesh) >= model.meshes.size())
      throw InputError(where(node_path + ".mesh"),
                       "mesh index " + std::to_string(n.mesh) + " out of range (" +
                           std::to_string(model.meshes.size()) + " meshes)");
    meshes_reached.insert(n.mesh);
    const tinygltf::Mesh& mesh = model.meshes[std::size_t(n.mesh)];
    const std::string mesh_path = "meshes[" + std::to_string(n.mesh) + "]";
    const std::string mesh_name = "mesh" + quoted_name(mesh.name) + " of node " +
                                  std::to_string(node_index) + quoted_name(n.name);
    // One object per node name (an unnamed node by its index): its
    // triangles merge into polygons and conform in meshes; another node
    // using the same mesh is another object.
    const int object = add_object(scene, !n.name.empty() ? n.name : node_path);
    const bool mirrored = determinant(m) < 0;
    for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
      const tinygltf::Primitive& prim = mesh.primitives[p];
      const std::string prim_path = mesh_path + ".primitives[" + std::to_string(p) + "]";
      const std::string prim_name = mesh_name + ", primitive " + std::to_string(p);
      if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1)
        throw InputError(where(prim_path + ".mode"),
                         prim_name + ": mode " + std::to_string(prim.mode) +
                             " (rule: TRIANGLES, mode 4; points, lines, strips and fans are "
                             "not read)");
      if (!prim.targets.empty())
        scene.warnings.push_back(where(prim_path) + ": " + prim_name +
                                 ": morph targets ignored (the mesh is read at rest)");
      if (prim.material < 0)
        throw InputError(where(prim_path), prim_name +
                                               " has no material (rule: every primitive names one; "
                                               "glTF's default material, base colour 1, would "
                                               "make it a perfect white reflector)");
      if (std::size_t(prim.material) >= model.materials.size())
        throw InputError(where(prim_path + ".material"),
                         prim_name + ": material index " + std::to_string(prim.material) +
                             " out of range (" + std::to_string(model.materials.size()) +
                             " materials)");
      auto position = prim.attributes.find("POSITION");
      if (position == prim.attributes.end())
        throw InputError(where(prim_path + ".attributes"),
                         prim_name +
                             " has no POSITION attribute (rule: every primitive has "
                             "vertex positions)");
      const std::vector<double> xyz = read_accessor(
          position->second, prim_path + ".attributes.POSITION", prim_name + ": POSITION",
          TINYGLTF_TYPE_VEC3, {TINYGLTF_COMPONENT_TYPE_FLOAT});
      const std::size_t vertex_count = xyz.size() / 3;
      std::vector<double> indices;
      if (prim.indices >= 0) {
        indices = read_accessor(
            prim.indices, prim_path + ".indices", prim_name + ": indices", TINYGLTF_TYPE_SCALAR,
            {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
             TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT});
      } else {
        indices.resize(vertex_count);
        for (std::size_t i = 0; i < vertex_count; ++i) indices[i] = double(i);
      }
      const std::string count_where =
          where(prim_path + (prim.indices >= 0 ? ".indices" : ".attributes.POSITION"));
      if (indices.size() % 3 != 0)
        throw InputError(count_where, prim_name + ": " + std::to_string(indices.size()) +
                                          " vertices (rule: TRIANGLES take a multiple of 3)");
      for (std::size_t i = 0; i < indices.size(); ++i)
        if (indices[i] >= double(vertex_count))
          throw InputError(where(prim_path + ".indices"),
                           prim_name + ": index " + std::to_string(std::uint64_t(indices[i])) +
                               " at position " + std::to_string(i) + " out of range (" +
                               std::to_string(vertex_count) + " vertices)");
      for (std::size_t t = 0; t < indices.size() / 3; ++t) {
        Face face;
        for (int k = 0; k < 3; ++k) {
          const std::size_t v = std::size_t(indices[3 * t + std::size_t(k)]);
          face.vertices.push_back(transform_point(m, {xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]}));
        }
        if (mirrored) std::swap(face.vertices[1], face.vertices[2]);
        face.material = material_base + prim.material;
        face.object = object;
        face.source = where(prim_path) + " triangle " + std::to_string(t) + " (" + mesh_name + ")";
        validate_polygon(face.vertices, face.source);
        scene.faces.push_back(std::move(face));
      }
    }
  }

  std::string file;
  const tinygltf::Model& model;
  Scene& scene;
  int material_base = 0;
  std::string scene_where;
  std::set<int> meshes_reached;
};

// Textures are not used: keep tinygltf from decoding images.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                const unsigned char*, int, void*) {
  return true;
}

}  // namespace

void read_gltf(const std::string& path, Scene& scene, bool binary) {
  const std::string bytes = read_text_file(path);
  if (bytes.size() > 0xFFFFFFFFu)
    throw InputError(path, "file larger than 4 GiB (rule: glTF lengths are 32-bit)");
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  const bool ok =
      binary ? loader.LoadBinaryFromMemory(&model, &err, &warn,
                                           reinterpret_cast<const unsigned char*>(bytes.data()),
                                           unsigned(bytes.size()), base_dir)
             : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), unsigned(bytes.size()),
                                          base_dir);
  auto one_line = [](std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    std::replace(s.begin(), s.end(), '\n', ';');
    return s;
  };
  if (!ok || !err.empty())
    throw InputError(path, "glTF parse error: " +
                               (err.empty() ? std::string("unreadable file") : one_line(err)));
  if (!warn.empty()) scene.warnings.push_back(path + ": " + one_line(warn));
  GltfSceneReader(path, model, scene).read();
}

}  // namespace penumbra::scene
