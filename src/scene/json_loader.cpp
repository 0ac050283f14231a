// The JSON scene format (docs/scene-format.md), read with nlohmann-json.
// nlohmann keeps no line numbers for values, so errors name the value by its
// path in the document ("file: polygons[3].vertices[1]: rule"); parse errors
// carry the line, column and byte nlohmann reports. Every key the format does
// not know becomes a warning naming its path (pbrt's ReportUnused).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>

#include "scene/loaders.h"
#include "util/error.h"
#include "util/json_depth.h"

namespace penumbra::scene {
namespace {

// ordered_json keeps the file's key order, so materials and warnings come in
// the order the user wrote them.
using Json = nlohmann::ordered_json;

class JsonSceneReader {
 public:
  JsonSceneReader(const std::string& path, Scene& scene) : file(path), scene(scene) {}

  void read(const Json& root) {
    expect_object(root, "");
    warn_unknown(root, "", {"materials", "polygons", "obj", "point_lights", "camera"});
    // The included OBJ first: its faces take the first indices, its
    // materials may be used (and redefined) below.
    if (root.contains("obj")) read_included_obj(root["obj"]);
    if (root.contains("materials")) read_materials(root["materials"]);
    if (root.contains("polygons")) read_polygons(root["polygons"]);
    if (root.contains("point_lights")) read_point_lights(root["point_lights"]);
    if (root.contains("camera")) read_camera(root["camera"]);
  }

 private:
  std::string where(const std::string& key_path) const {
    return key_path.empty() ? file : file + ": " + key_path;
  }

  static std::string member(const std::string& key_path, const std::string& key) {
    return key_path.empty() ? key : key_path + "." + key;
  }

  static std::string element(const std::string& key_path, std::size_t i) {
    return key_path + "[" + std::to_string(i) + "]";
  }

  void expect_object(const Json& j, const std::string& key_path) const {
    if (!j.is_object())
      throw InputError(where(key_path), std::string("expected an object, found ") + j.type_name());
  }

  void expect_array(const Json& j, const std::string& key_path) const {
    if (!j.is_array())
      throw InputError(where(key_path), std::string("expected an array, found ") + j.type_name());
  }

  void warn_unknown(const Json& object, const std::string& key_path,
                    std::initializer_list<const char*> known) {
    for (const auto& item : object.items()) {
      bool is_known = false;
      for (const char* k : known) is_known = is_known || item.key() == k;
      if (!is_known)
        scene.warnings.push_back(where(member(key_path, item.key())) + ": unknown key '" +
                                 item.key() + "' (ignored)");
    }
  }

  const Json& required(const Json& object, const std::string& key_path, const char* key) const {
    if (!object.contains(key))
      throw InputError(where(key_path), std::string("missing required key '") + key + "'");
    return object[key];
  }

  std::string read_string(const Json& j, const std::string& key_path) const {
    if (!j.is_string())
      throw InputError(where(key_path), std::string("expected a string, found ") + j.type_name());
    return j.get<std::string>();
  }

  double read_number(const Json& j, const std::string& key_path) const {
    if (!j.is_number())
      throw InputError(where(key_path), std::string("expected a number, found ") + j.type_name());
    const double v = j.get<double>();
    if (!std::isfinite(v)) throw InputError(where(key_path), "non-finite number");
    return v;
  }

  std::array<double, 3> read_triple(const Json& j, const std::string& key_path) const {
    if (!j.is_array() || j.size() != 3)
      throw InputError(where(key_path), "expected an array of 3 numbers");
    return {read_number(j[0], element(key_path, 0)), read_number(j[1], element(key_path, 1)),
            read_number(j[2], element(key_path, 2))};
  }

  Vec3 read_vec3(const Json& j, const std::string& key_path) const {
    const auto t = read_triple(j, key_path);
    return {t[0], t[1], t[2]};
  }

  Rgb read_rgb(const Json& j, const std::string& key_path) const {
    const auto t = read_triple(j, key_path);
    return {t[0], t[1], t[2]};
  }

  void read_included_obj(const Json& j) {
    const std::string relative = read_string(j, "obj");
    const std::filesystem::path p = std::filesystem::path(file).parent_path() / relative;
    const std::string obj_path = p.lexically_normal().string();
    // Name the JSON key if the OBJ is missing; errors inside it name its lines.
    read_text_file(obj_path, where("obj"));
    read_obj(obj_path, scene);
  }

  void read_materials(const Json& j) {
    expect_object(j, "materials");
    for (const auto& item : j.items()) {
      const std::string key_path = member("materials", item.key());
      const Json& m = item.value();
      expect_object(m, key_path);
      warn_unknown(m, key_path, {"reflectance", "exitance"});
      Material material;
      material.name = item.key();
      material.reflectance =
          read_rgb(required(m, key_path, "reflectance"), member(key_path, "reflectance"));
      if (m.contains("exitance"))
        material.exitance = read_rgb(m["exitance"], member(key_path, "exitance"));
      validate_material(material, where(member(key_path, "reflectance")),
                        where(member(key_path, "exitance")), scene.warnings);
      // A material of the included OBJ's MTL may be redefined here.
      const int existing = find_material(scene, material.name);
      if (existing >= 0)
        scene.materials[std::size_t(existing)] = material;
      else
        scene.materials.push_back(material);
    }
  }

  void read_polygons(const Json& j) {
    expect_array(j, "polygons");
    for (std::size_t i = 0; i < j.size(); ++i) {
      const std::string key_path = element("polygons", i);
      const Json& p = j[i];
      expect_object(p, key_path);
      warn_unknown(p, key_path, {"vertices", "material", "object"});
      const std::string vertices_path = member(key_path, "vertices");
      const Json& vs = required(p, key_path, "vertices");
      expect_array(vs, vertices_path);
      Face face;
      for (std::size_t k = 0; k < vs.size(); ++k)
        face.vertices.push_back(read_vec3(vs[k], element(vertices_path, k)));
      const std::string material_path = member(key_path, "material");
      const std::string material = read_string(required(p, key_path, "material"), material_path);
      face.material = find_material(scene, material);
      if (face.material < 0)
        throw InputError(where(material_path), "unknown material '" + material + "'");
      const std::string object =
          p.contains("object") ? read_string(p["object"], member(key_path, "object")) : "default";
      face.object = add_object(scene, object);
      face.source = where(key_path);
      validate_polygon(face.vertices, face.source);
      scene.faces.push_back(std::move(face));
    }
  }

  void read_point_lights(const Json& j) {
    expect_array(j, "point_lights");
    for (std::size_t i = 0; i < j.size(); ++i) {
      const std::string key_path = element("point_lights", i);
      const Json& l = j[i];
      expect_object(l, key_path);
      warn_unknown(l, key_path, {"position", "intensity"});
      PointLight light;
      light.position = read_vec3(required(l, key_path, "position"), member(key_path, "position"));
      light.intensity = read_rgb(required(l, key_path, "intensity"), member(key_path, "intensity"));
      light.source = where(key_path);
      validate_point_light(light, light.source);
      scene.point_lights.push_back(light);
    }
  }

  void read_camera(const Json& j) {
    expect_object(j, "camera");
    warn_unknown(j, "camera", {"eye", "look_at", "up", "fov"});
    Camera camera;
    camera.eye = read_vec3(required(j, "camera", "eye"), "camera.eye");
    camera.look_at = read_vec3(required(j, "camera", "look_at"), "camera.look_at");
    if (j.contains("up")) camera.up = read_vec3(j["up"], "camera.up");
    if (j.contains("fov")) camera.fov_degrees = read_number(j["fov"], "camera.fov");
    validate_camera(camera, where("camera"));
    scene.camera = camera;
  }

  std::string file;  // the JSON file, as named in messages
  Scene& scene;
};

// nlohmann's what() starts with "[json.exception.parse_error.101] ".
std::string without_exception_id(const std::string& what) {
  const auto close = what.find("] ");
  return what.rfind("[json.exception.", 0) == 0 && close != std::string::npos
             ? what.substr(close + 2)
             : what;
}

}  // namespace

void read_json(const std::string& path, Scene& scene) {
  const std::string text = read_text_file(path);
  check_json_depth(text, path);
  Json root;
  try {
    root = Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path,
                     without_exception_id(e.what()) + " (byte " + std::to_string(e.byte) + ")");
  } catch (const nlohmann::json::out_of_range& e) {
    // 406: a number too large for a double, e.g. 1e999. nlohmann gives no
    // position for it; the message quotes the number, so find its line.
    const std::string message = without_exception_id(e.what());
    if (e.id == 406) {
      const auto open = message.find('\''), close = message.rfind('\'');
      const std::string number =
          open < close ? message.substr(open + 1, close - open - 1) : std::string();
      const auto offset = number.empty() ? std::string::npos : text.find(number);
      const std::string line =
          offset == std::string::npos
              ? ""
              : " at line " +
                    std::to_string(
                        1 + std::count(text.begin(), text.begin() + std::ptrdiff_t(offset), '\n'));
      throw InputError(path, "parse error" + line + ": non-finite number: " + message);
    }
    throw InputError(path, "parse error: " + message);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, "parse error: " + without_exception_id(e.what()));
  }
  JsonSceneReader(path, scene).read(root);
}

}  // namespace penumbra::scene
