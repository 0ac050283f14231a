// OBJ/MTL reading through tinyobjloader (the Debian build, linked as
// tinyobjloader::tinyobjloader_double, whose CMake target defines
// TINYOBJLOADER_USE_DOUBLE for us; the implementation lives in the library).
//
// tinyobjloader parses the structure (groups, faces, indices, materials). A
// light scan of the text maps the k-th `v` and `f` line to its line number,
// so errors can name lines, and catches what tinyobjloader accepts silently
// or reports only as a warning:
//  - `v nan 0 0` parses as (0, 0, 0) (its number parser knows no nan/inf);
//  - an `f` line with fewer than 3 vertices is dropped (face numbering would
//    shift), and one with more than 255 has its count truncated (unsigned char);
//  - an out-of-range vertex index is only a warning;
//  - `usemtl` of an unknown name, or a missing MTL file, is only a warning;
//  - `Kd 0.5` sets (0.5, 0, 0), not the grey the MTL spec means (we require
//    three numbers);
//  - its number parser is not correctly rounded: "0.75", exactly a double,
//    reads as 0.7500000000000001. The scan reads the numbers of `v`, `Kd` and
//    `Ke` lines with strtod (correctly rounded, as nlohmann-json is, so OBJ
//    and JSON scenes agree bit for bit) and we use those, after checking that
//    they agree with tinyobjloader's to 1e-9 relative: that also proves the
//    k-th `v` line of the scan is tinyobjloader's k-th vertex.
// The scan mirrors tinyobjloader's line splitting ("\n", "\r\n" or "\r") and
// its keyword tests, so both agree on which line is the k-th `f`.
#include <tiny_obj_loader.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <type_traits>

#include "scene/loaders.h"
#include "util/error.h"

static_assert(std::is_same_v<tinyobj::real_t, double>,
              "the scene module links tinyobjloader_double, whose target defines "
              "TINYOBJLOADER_USE_DOUBLE; tinyobj::real_t must match the library");

namespace penumbra::scene {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t'; }

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split_words(const char* s) {
  std::vector<std::string> words;
  std::istringstream in(s);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// Calls visit(line_number, text after leading blanks) for every non-empty,
// non-comment line, splitting lines as tinyobjloader's safeGetline does.
template <typename Visit>
void for_each_line(const std::string& text, Visit visit) {
  int line_number = 0;
  std::size_t i = 0;
  while (i < text.size()) {
    std::size_t j = i;
    while (j < text.size() && text[j] != '\n' && text[j] != '\r') ++j;
    ++line_number;
    std::string line = text.substr(i, j - i);
    if (j < text.size() && text[j] == '\r' && j + 1 < text.size() && text[j + 1] == '\n') ++j;
    i = j + 1;
    const char* token = line.c_str();
    token += std::strspn(token, " \t");
    if (token[0] == '\0' || token[0] == '#') continue;
    visit(line_number, token);
  }
}

// Reads `words[1..count]` as finite numbers (the text, so that nan and inf
// are seen before tinyobjloader turns them into 0).
std::vector<double> read_numbers(const std::vector<std::string>& words, std::size_t count,
                                 const std::string& where, const std::string& what) {
  if (words.size() < count + 1)
    throw InputError(where, "parse error: `" + words[0] + "` needs " + std::to_string(count) +
                                " numbers (" + what + ")");
  std::vector<double> values;
  for (std::size_t k = 1; k <= count; ++k) {
    const char* begin = words[k].c_str();
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    if (end == begin || *end != '\0')
      throw InputError(where, "parse error: '" + words[k] + "' is not a number");
    if (!std::isfinite(v))
      throw InputError(where, "non-finite number '" + words[k] + "' in `" + words[0] + "` line");
    values.push_back(v);
  }
  return values;
}

Vec3 read_vec3(const std::vector<std::string>& words, const std::string& where) {
  const std::vector<double> v = read_numbers(words, 3, where, "x y z");
  return {v[0], v[1], v[2]};
}

Rgb read_rgb(const std::vector<std::string>& words, const std::string& where) {
  const std::vector<double> v = read_numbers(words, 3, where, "r g b");
  return {v[0], v[1], v[2]};
}

// tinyobjloader's value of a number agrees with strtod's to rounding.
bool agrees(double ours, double theirs) {
  return std::abs(ours - theirs) <= 1e-9 * std::abs(ours) + 1e-300;
}

struct FaceLine {
  int line = 0;
  int vertex_count = 0;
  int usemtl = -1;  // index into ObjIndex::usemtls of the `usemtl` in force, or -1
};

struct UsemtlLine {
  int line = 0;
  std::string name;
};

struct MtllibLine {
  int line = 0;
  std::vector<std::string> files;
};

struct ObjIndex {
  std::vector<int> v_lines;    // line of the k-th `v`
  std::vector<Vec3> v_values;  // its coordinates, correctly rounded
  std::vector<FaceLine> f_lines;
  std::vector<UsemtlLine> usemtls;
  std::vector<MtllibLine> mtllibs;
  int first_line_or_point = 0;  // first `l` or `p` line, 0 if none
};

ObjIndex scan_obj(const std::string& path, const std::string& text) {
  ObjIndex index;
  for_each_line(text, [&](int line, const char* token) {
    const std::string where = path + ":" + std::to_string(line);
    if (token[0] == 'v' && is_space(token[1])) {
      index.v_values.push_back(read_vec3(split_words(token), where));
      index.v_lines.push_back(line);
    } else if (token[0] == 'f' && is_space(token[1])) {
      const std::size_t count = split_words(token + 2).size();
      if (count < 3)
        throw InputError(where,
                         "polygon has fewer than 3 vertices (" + std::to_string(count) + ")");
      if (count > 255)
        throw InputError(where, "face has " + std::to_string(count) +
                                    " vertices, more than tinyobjloader's 255");
      index.f_lines.push_back({line, int(count), int(index.usemtls.size()) - 1});
    } else if (std::strncmp(token, "usemtl", 6) == 0) {
      // tinyobjloader tests "usemtl" without a following blank; so do we.
      const std::vector<std::string> words = split_words(token + 6);
      index.usemtls.push_back({line, words.empty() ? "" : words[0]});
    } else if (std::strncmp(token, "mtllib", 6) == 0 && is_space(token[6])) {
      index.mtllibs.push_back({line, split_words(token + 7)});
    } else if ((token[0] == 'l' || token[0] == 'p') && is_space(token[1])) {
      if (index.first_line_or_point == 0) index.first_line_or_point = line;
    }
  });
  return index;
}

// One material of an MTL file with the lines that define it.
struct MtlEntry {
  tinyobj::material_t material{};  // value-initialized: an aggregate with enum members
  std::string name;                // trimmed
  std::string file;
  int newmtl_line = 0, kd_line = 0, ke_line = 0;
  Rgb kd, ke;  // correctly rounded values of the Kd and Ke lines
};

// Reads one MTL file: tinyobjloader parses it, a light scan records the lines
// of `newmtl`, `Kd` and `Ke` and checks their numbers.
std::vector<MtlEntry> read_mtl(const std::string& path, const std::string& where_named) {
  const std::string text = read_text_file(path, where_named);
  std::vector<MtlEntry> entries;
  bool in_kept_material = false;  // Kd/Ke lines belong to entries.back()
  for_each_line(text, [&](int line, const char* token) {
    const std::string where = path + ":" + std::to_string(line);
    if (std::strncmp(token, "newmtl", 6) == 0 && is_space(token[6])) {
      // tinyobjloader keeps a material only if its raw name is non-empty.
      in_kept_material = !std::string(token + 7).empty();
      if (!in_kept_material) return;
      MtlEntry e;
      e.name = trim(token + 7);
      if (e.name.empty()) throw InputError(where, "parse error: material with an empty name");
      e.file = path;
      e.newmtl_line = line;
      entries.push_back(std::move(e));
    } else if (token[0] == 'K' && (token[1] == 'd' || token[1] == 'e') && is_space(token[2])) {
      const Rgb value = read_rgb(split_words(token), where);
      if (!in_kept_material) return;  // not in a kept material: tinyobjloader drops it too
      MtlEntry& e = entries.back();
      (token[1] == 'd' ? e.kd_line : e.ke_line) = line;
      (token[1] == 'd' ? e.kd : e.ke) = value;
    }
  });

  std::map<std::string, int> map;
  std::vector<tinyobj::material_t> materials;
  std::string warn, err;
  std::istringstream in(text);
  tinyobj::LoadMtl(&map, &materials, &in, &warn, &err);
  if (!err.empty()) throw InputError(path, "parse error: " + trim(err));
  if (materials.size() != entries.size())
    throw InputError(path, "parse error: found " + std::to_string(entries.size()) +
                               " `newmtl` lines but tinyobjloader read " +
                               std::to_string(materials.size()) + " materials");
  for (std::size_t k = 0; k < entries.size(); ++k) {
    MtlEntry& e = entries[k];
    e.material = materials[k];
    for (int c = 0; c < 3; ++c)
      if (!agrees(e.kd[c], e.material.diffuse[c]) || !agrees(e.ke[c], e.material.emission[c]))
        throw InputError(
            path + ":" + std::to_string(e.newmtl_line),
            "parse error: tinyobjloader read material '" + e.name + "' differently (Kd or Ke)");
  }
  return entries;
}

// Hands tinyobjloader the materials we loaded before parsing (all files of
// all `mtllib` lines: tinyobjloader itself stops at the first file of a line
// that opens). Names are trimmed: tinyobjloader keeps trailing blanks of
// `newmtl` names but not of `usemtl` names.
class PreloadedMaterials : public tinyobj::MaterialReader {
 public:
  explicit PreloadedMaterials(const std::vector<MtlEntry>& preloaded) : entries(preloaded) {}
  bool operator()(const std::string&, std::vector<tinyobj::material_t>* materials,
                  std::map<std::string, int>* map, std::string*, std::string*) override {
    if (materials->empty()) {
      for (std::size_t k = 0; k < entries.size(); ++k) {
        materials->push_back(entries[k].material);
        materials->back().name = entries[k].name;
        (*map)[entries[k].name] = int(k);
      }
    }
    return true;
  }

 private:
  const std::vector<MtlEntry>& entries;
};

}  // namespace

void read_obj(const std::string& path, Scene& scene) {
  const std::string text = read_text_file(path);
  const ObjIndex index = scan_obj(path, text);
  const std::filesystem::path directory = std::filesystem::path(path).parent_path();

  // Materials of every mtllib line, in order; a repeated name keeps its first
  // definition (as tinyobjloader does within one file).
  std::vector<MtlEntry> mtl;
  for (const MtllibLine& lib : index.mtllibs) {
    const std::string where = path + ":" + std::to_string(lib.line);
    if (lib.files.empty()) throw InputError(where, "parse error: `mtllib` names no file");
    for (const std::string& file : lib.files) {
      for (MtlEntry& e : read_mtl((directory / file).string(), where)) {
        bool repeated = false;
        for (const MtlEntry& seen : mtl) repeated = repeated || seen.name == e.name;
        if (repeated)
          scene.warnings.push_back(e.file + ":" + std::to_string(e.newmtl_line) + ": material '" +
                                   e.name + "' is defined again; the first definition is used");
        else
          mtl.push_back(std::move(e));
      }
    }
  }

  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warn, err;
  std::istringstream in(text);
  PreloadedMaterials reader(mtl);
  // No triangulation: polygons are kept whole (merging and meshing are ours).
  const bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &in, &reader,
                                   /*triangulate=*/false, /*default_vcols_fallback=*/false);
  if (!ok || !err.empty()) {
    // tinyobjloader's messages end "line N.)": report it as path:N.
    const std::string message = trim(err);
    const auto at = message.rfind("line ");
    const int line = at == std::string::npos ? 0 : std::atoi(message.c_str() + at + 5);
    throw InputError(line > 0 ? path + ":" + std::to_string(line) : path,
                     "parse error: " + message);
  }

  const std::size_t vertex_count = attrib.vertices.size() / 3;
  if (vertex_count != index.v_lines.size())
    throw InputError(path, "parse error: found " + std::to_string(index.v_lines.size()) +
                               " `v` lines but tinyobjloader read " + std::to_string(vertex_count) +
                               " vertices");
  const std::vector<Vec3>& vertices = index.v_values;
  for (std::size_t k = 0; k < vertex_count; ++k) {
    const std::string where = path + ":" + std::to_string(index.v_lines[k]);
    for (int c = 0; c < 3; ++c) {
      const double theirs = attrib.vertices[3 * k + std::size_t(c)];
      // tinyobjloader's parser may overflow where strtod did not.
      if (!std::isfinite(theirs)) throw InputError(where, "non-finite vertex coordinate");
      if (!agrees(vertices[k][c], theirs))
        throw InputError(where, "parse error: tinyobjloader read this vertex differently");
    }
  }

  // Materials: index in tinyobjloader's list -> index in the scene.
  std::vector<int> material_index(mtl.size());
  for (std::size_t k = 0; k < mtl.size(); ++k) {
    Material material{mtl[k].name, mtl[k].kd, mtl[k].ke};
    const std::string at = mtl[k].file + ":";
    validate_material(material,
                      at + std::to_string(mtl[k].kd_line ? mtl[k].kd_line : mtl[k].newmtl_line),
                      at + std::to_string(mtl[k].ke_line ? mtl[k].ke_line : mtl[k].newmtl_line),
                      scene.warnings);
    if (mtl[k].kd_line == 0)
      scene.warnings.push_back(at + std::to_string(mtl[k].newmtl_line) + ": material '" +
                               material.name + "' has no Kd; its reflectance is 0");
    material_index[k] = find_material(scene, material.name);
    if (material_index[k] < 0) {
      scene.materials.push_back(material);
      material_index[k] = int(scene.materials.size()) - 1;
    }
  }

  // Faces: the shapes are in file order and so are their faces, so the k-th
  // face is the k-th `f` line.
  std::size_t face_number = 0;
  for (const tinyobj::shape_t& shape : shapes) {
    const std::string name = trim(shape.name);
    const int object = add_object(scene, name.empty() ? "default" : name);
    std::size_t offset = 0;
    for (std::size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f, ++face_number) {
      const int count = shape.mesh.num_face_vertices[f];
      if (face_number >= index.f_lines.size() || index.f_lines[face_number].vertex_count != count)
        throw InputError(path, "parse error: cannot match tinyobjloader's face " +
                                   std::to_string(face_number + 1) + " to an `f` line");
      const FaceLine& line = index.f_lines[face_number];
      const std::string where = path + ":" + std::to_string(line.line);

      Face face;
      for (int k = 0; k < count; ++k) {
        const int v = shape.mesh.indices[offset + std::size_t(k)].vertex_index;
        if (v < 0 || std::size_t(v) >= vertex_count)
          throw InputError(where, "vertex index out of range (vertex " + std::to_string(k + 1) +
                                      " of the face; the file has " + std::to_string(vertex_count) +
                                      " vertices)");
        face.vertices.push_back(vertices[std::size_t(v)]);
      }
      offset += std::size_t(count);

      const int m = shape.mesh.material_ids[f];
      if (m < 0 || std::size_t(m) >= mtl.size()) {
        if (line.usemtl < 0)
          throw InputError(where, "face has no material (no `usemtl` before it)");
        const UsemtlLine& use = index.usemtls[std::size_t(line.usemtl)];
        throw InputError(path + ":" + std::to_string(use.line),
                         "unknown material '" + use.name +
                             "' (not in any `mtllib` file; used "
                             "by the face at line " +
                             std::to_string(line.line) + ")");
      }
      validate_polygon(face.vertices, where);
      face.material = material_index[std::size_t(m)];
      face.object = object;
      face.source = where;
      scene.faces.push_back(std::move(face));
    }
  }
  if (face_number != index.f_lines.size())
    throw InputError(path, "parse error: found " + std::to_string(index.f_lines.size()) +
                               " `f` lines but tinyobjloader read " + std::to_string(face_number) +
                               " faces");

  if (index.first_line_or_point)
    scene.warnings.push_back(path + ":" + std::to_string(index.first_line_or_point) +
                             ": OBJ line (`l`) and point (`p`) elements are ignored");
  std::istringstream warnings(warn);
  for (std::string w; std::getline(warnings, w);)
    if (!trim(w).empty()) scene.warnings.push_back(path + ": tinyobjloader: " + trim(w));
}

}  // namespace penumbra::scene
