// The writers of the generated interiors (interior_writer.h): JSON with the
// polygons inline, or JSON, OBJ and MTL; every coordinate a whole number of
// micrometres.
#include "scene/interior_writer.h"

#include <algorithm>
#include <charconv>
#include <numeric>
#include <unordered_map>

#include "scene/interior_materials.h"

namespace penumbra::scene::interior {

namespace {

void append_micrometres(std::string& out, std::int64_t v) {
  if (v < 0) {
    out += '-';
    v = -v;
  }
  char buffer[24];
  char* end = std::to_chars(buffer, buffer + sizeof buffer, v / 1'000'000).ptr;
  out.append(buffer, end);
  std::int64_t frac = v % 1'000'000;
  if (frac == 0) return;
  char digits[7] = "000000";
  for (int k = 5; k >= 0; --k, frac /= 10) digits[k] = char('0' + frac % 10);
  int n = 6;
  while (digits[n - 1] == '0') --n;
  out += '.';
  out.append(digits, std::size_t(n));
}

// A point's three coordinates, `separator` between them.
void append_point(std::string& out, const Point& q, const char* separator) {
  append_micrometres(out, q[0]);
  out += separator;
  append_micrometres(out, q[1]);
  out += separator;
  append_micrometres(out, q[2]);
}

void append_number(std::string& out, double v) {
  char buffer[32];
  char* end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
  out.append(buffer, end);
}

void append_triple(std::string& out, const Rgb& c, const char* separator) {
  for (int k = 0; k < 3; ++k) {
    if (k) out += separator;
    append_number(out, c[k]);
  }
}

// Polygons in writing order: grouped by object, in generation order within.
std::vector<std::uint32_t> writing_order(const Geometry& g) {
  std::vector<std::uint32_t> order(g.polygons.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return g.polygons[a].object < g.polygons[b].object;
  });
  return order;
}

std::string camera_json(const CameraSpec& c) {
  std::string s = "\"camera\": {\"eye\": [";
  const Point e = quantize(c.eye), l = quantize(c.look_at);
  for (int k = 0; k < 3; ++k) {
    if (k) s += ", ";
    append_micrometres(s, e[std::size_t(k)]);
  }
  s += "], \"look_at\": [";
  for (int k = 0; k < 3; ++k) {
    if (k) s += ", ";
    append_micrometres(s, l[std::size_t(k)]);
  }
  s += "], \"up\": [0, 1, 0], \"fov\": ";
  append_number(s, c.fov);
  s += "}";
  return s;
}

std::string materials_json(const std::vector<bool>& used) {
  std::string s = "\"materials\": {\n";
  bool first = true;
  for (int m = 0; m < kMaterialCount; ++m) {
    if (!used[std::size_t(m)]) continue;
    if (!first) s += ",\n";
    first = false;
    s += "  \"";
    s += kMaterials[std::size_t(m)].name;
    s += "\": {\"reflectance\": [";
    append_triple(s, kMaterials[std::size_t(m)].reflectance, ", ");
    s += "]";
    if (!exitance_of(m).is_zero()) {
      s += ", \"exitance\": [";
      append_triple(s, exitance_of(m), ", ");
      s += "]";
    }
    s += "}";
  }
  s += "\n}";
  return s;
}

}  // namespace

void write_inline(const Geometry& g, const std::vector<bool>& used, const CameraSpec& camera,
                  GeneratedInterior& out) {
  std::string& s = out.json;
  s.reserve(g.points.size() * 30 + g.polygons.size() * 60);
  s += "{\n";
  s += materials_json(used);
  s += ",\n";
  s += camera_json(camera);
  s += ",\n\"polygons\": [\n";
  bool first = true;
  for (std::uint32_t index : writing_order(g)) {
    const Polygon& p = g.polygons[index];
    if (!first) s += ",\n";
    first = false;
    s += "{\"vertices\": [";
    for (std::uint32_t k = 0; k < p.count; ++k) {
      const Point& q = g.points[p.first + k];
      s += k ? ", [" : "[";
      append_point(s, q, ", ");
      s += "]";
    }
    s += "], \"material\": \"";
    s += kMaterials[p.material].name;
    s += "\", \"object\": \"";
    s += kObjects[p.object];
    s += "\"}";
  }
  s += "\n]\n}\n";
}

namespace {

struct PointHash {
  std::size_t operator()(const Point& p) const {
    std::uint64_t h = Rng::mix(std::uint64_t(p[0]));
    h = Rng::mix(h ^ std::uint64_t(p[1]));
    return std::size_t(Rng::mix(h ^ std::uint64_t(p[2])));
  }
};

}  // namespace

void write_obj(const Geometry& g, const std::vector<bool>& used, const CameraSpec& camera,
               const std::string& stem, std::uint64_t seed, std::size_t target,
               GeneratedInterior& out) {
  const std::vector<std::uint32_t> order = writing_order(g);
  // Vertices: each distinct point once, in order of first use.
  std::unordered_map<Point, std::uint32_t, PointHash> index;
  index.reserve(g.points.size());
  std::vector<std::uint32_t> ids(g.points.size());
  std::string v, f;
  v.reserve(g.points.size() * 20);
  f.reserve(g.polygons.size() * 40);
  int object = -1, material = -1;
  for (std::uint32_t pi : order) {
    const Polygon& p = g.polygons[pi];
    if (p.object != object) {
      object = p.object;
      f += "o ";
      f += kObjects[p.object];
      f += '\n';
    }
    if (p.material != material) {
      material = p.material;
      f += "usemtl ";
      f += kMaterials[p.material].name;
      f += '\n';
    }
    f += 'f';
    for (std::uint32_t k = 0; k < p.count; ++k) {
      const Point& q = g.points[p.first + k];
      auto [it, inserted] = index.try_emplace(q, std::uint32_t(index.size() + 1));
      if (inserted) {
        v += "v ";
        append_point(v, q, " ");
        v += '\n';
      }
      f += ' ';
      char buffer[16];
      char* end = std::to_chars(buffer, buffer + sizeof buffer, it->second).ptr;
      f.append(buffer, end);
    }
    f += '\n';
  }
  out.obj = "# penumbra generate --faces " + std::to_string(target) + " --seed " +
            std::to_string(seed) + " (docs/scene-format.md, \"Generated interiors\")\n";
  out.obj += "mtllib " + stem + ".mtl\n";
  out.obj += v;
  out.obj += f;

  out.mtl = "# materials of " + stem + ".obj\n";
  for (int m = 0; m < kMaterialCount; ++m) {
    if (!used[std::size_t(m)]) continue;
    out.mtl += "newmtl ";
    out.mtl += kMaterials[std::size_t(m)].name;
    out.mtl += "\nKd ";
    append_triple(out.mtl, kMaterials[std::size_t(m)].reflectance, " ");
    out.mtl += "\nKe ";
    append_triple(out.mtl, exitance_of(m), " ");
    out.mtl += "\n";
  }

  out.json = "{\n\"obj\": \"" + stem + ".obj\",\n" + camera_json(camera) + "\n}\n";
}

}  // namespace penumbra::scene::interior
