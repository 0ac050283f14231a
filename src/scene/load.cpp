// load_scene: choose the reader by extension (OBJ, JSON, glTF), validate the whole scene, warn
// about what it does not use, merge coplanar adjacent faces and finish them.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "scene/loaders.h"
#include "util/error.h"

namespace penumbra::scene {

std::string read_text_file(const std::string& path, const std::string& where) {
  namespace fs = std::filesystem;
  const std::string w = where.empty() ? path : where;
  // When the error is reported at another place (the line naming the file),
  // name the file in the rule too.
  const std::string what = where.empty() ? "" : " '" + path + "'";
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(w, "cannot open file" + what + ": it does not exist");
  if (fs::is_directory(path, ec))
    throw InputError(w, "cannot open file" + what + ": it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(w, "cannot open file" + what + ": it is not readable");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw InputError(w, "cannot read file" + what);
  return s.str();
}

int add_object(Scene& scene, const std::string& name) {
  for (std::size_t i = 0; i < scene.object_names.size(); ++i)
    if (scene.object_names[i] == name) return int(i);
  scene.object_names.push_back(name);
  return int(scene.object_names.size()) - 1;
}

int find_material(const Scene& scene, const std::string& name) {
  for (std::size_t i = 0; i < scene.materials.size(); ++i)
    if (scene.materials[i].name == name) return int(i);
  return -1;
}

Scene load_scene(const std::string& path) {
  Scene scene;
  scene.path = path;
  std::string extension = std::filesystem::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (extension == ".obj")
    read_obj(path, scene);
  else if (extension == ".json")
    read_json(path, scene);
  else if (extension == ".gltf" || extension == ".glb")
    read_gltf(path, scene, extension == ".glb");
  else
    throw InputError(path, "unknown scene file type '" + extension +
                               "' (expected .obj, .json, .gltf or .glb)");

  validate_scene(scene);

  std::vector<bool> used(scene.materials.size(), false);
  for (const Face& f : scene.faces) used[std::size_t(f.material)] = true;
  for (std::size_t m = 0; m < used.size(); ++m)
    if (!used[m])
      scene.warnings.push_back(path + ": material '" + scene.materials[m].name +
                               "' is not used by any polygon");

  merge_coplanar_faces(scene);
  return scene;
}

}  // namespace penumbra::scene
