// Scenes built in code for tests: quads, boxes, the paper's configurations.
#pragma once

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "discontinuity/critical.h"
#include "scene/generate.h"
#include "scene/scene.h"
#include "support/cli.h"

namespace penumbra::test {

inline int add_material(scene::Scene& s, const std::string& name, Rgb rho, Rgb exitance = {}) {
  s.materials.push_back({name, rho, exitance});
  return int(s.materials.size()) - 1;
}

// Adds a polygon (counter-clockwise seen from the front).
inline int add_face(scene::Scene& s, std::vector<Vec3> vertices, int material, int object = -1) {
  scene::Face f;
  f.vertices = std::move(vertices);
  f.material = material;
  f.object = object >= 0 ? object : int(s.faces.size()) + 1000;
  f.source = "test face " + std::to_string(s.faces.size());
  scene::finish_face(f);
  s.faces.push_back(std::move(f));
  return int(s.faces.size()) - 1;
}

// A scene of the given polygons, all of one grey material, polygon i in
// object objects[i] (faces of one object conform in meshes).
inline scene::Scene scene_of_polygons(const std::vector<std::vector<Vec3>>& polygons,
                                      const std::vector<int>& objects) {
  scene::Scene s;
  s.materials.push_back({"grey", Rgb::all(0.5), Rgb::all(0)});
  for (std::size_t i = 0; i < polygons.size(); ++i) {
    scene::Face f;
    f.vertices = polygons[i];
    f.material = 0;
    f.object = objects[i];
    f.source = "test:" + std::to_string(i + 1);
    scene::finish_face(f);
    s.faces.push_back(std::move(f));
  }
  return s;
}

// Axis-aligned rectangle in the plane z = z0 facing +z (up = true) or -z.
inline int add_rect_z(scene::Scene& s, double x0, double x1, double y0, double y1, double z0,
                      bool up, int material, int object = -1) {
  if (up)
    return add_face(s, {{x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0}}, material, object);
  return add_face(s, {{x0, y0, z0}, {x0, y1, z0}, {x1, y1, z0}, {x1, y0, z0}}, material, object);
}

// The six faces of the box [lo, hi], normals pointing inward (inside = true)
// or outward; all in one object.
inline void add_box(scene::Scene& s, Vec3 lo, Vec3 hi, bool inside, int material, int object) {
  Vec3 c[8];
  for (int i = 0; i < 8; ++i)
    c[i] = {i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z};
  // Outward-facing quads (counter-clockwise seen from outside).
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    std::vector<Vec3> v{c[f[0]], c[f[1]], c[f[2]], c[f[3]]};
    if (inside) std::reverse(v.begin(), v.end());
    add_face(s, v, material, object);
  }
}

// A floor and a wall meeting at a right angle along x = 0, one object (so
// their meshes conform along the shared edge).
inline scene::Scene floor_and_wall() {
  scene::Scene s;
  int grey = add_material(s, "grey", Rgb::all(0.5));
  add_rect_z(s, 0, 1, 0, 1, 0, true, grey, 0);
  add_face(s, {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}, grey, 0);  // faces +x
  return s;
}

// The furnace: the unit cube seen from inside, every face with reflectance
// 0.5 and exitance 1 (so B = E / (1 - rho) = 2 everywhere), optionally with a
// floating block of the same material inside.
inline scene::Scene furnace_cube(bool inner_block) {
  scene::Scene s;
  int m = add_material(s, "furnace", Rgb::all(0.5), Rgb::all(1));
  add_box(s, {0, 0, 0}, {1, 1, 1}, true, m, 0);
  if (inner_block) add_box(s, {0.3, 0.3, 0.1}, {0.6, 0.7, 0.4}, false, m, 1);  // floating
  return s;
}

// A critical segment of the given degree on face 0 of `s`, from a to b
// (points in world space, on the face).
inline discontinuity::CriticalSegment segment(const scene::Scene& s, Vec3 a, Vec3 b, int degree) {
  discontinuity::CriticalSegment c;
  c.face = 0;
  c.a = s.faces[0].frame.to_local(a);
  c.b = s.faces[0].frame.to_local(b);
  c.degree = degree;
  return c;
}

// The unit square in the plane z = 0 facing +z, grey.
inline scene::Scene unit_square() {
  scene::Scene s;
  int m = add_material(s, "grey", Rgb::all(0.5));
  add_rect_z(s, 0, 1, 0, 1, 0, true, m);
  return s;
}

// A floor lit by a square lamp, with a small blocker above it.
inline scene::Scene lit_floor() {
  scene::Scene s;
  s.path = "lit_floor";
  int light = add_material(s, "light", Rgb::all(0), Rgb(12, 10, 8));
  int white = add_material(s, "white", Rgb::all(0.6));
  add_rect_z(s, -0.25, 0.25, -0.25, 0.25, 1.0, false, light);
  add_rect_z(s, -1, 1, -1, 1, 0.0, true, white);
  add_rect_z(s, 0.2, 0.4, -0.1, 0.1, 0.5, true, white);
  return s;
}

// A generated office of about `faces` faces (`penumbra generate`, seed 1:
// rooms behind walls with doors, luminaires, furniture at arbitrary angles,
// a distant sun through windows), written to a scratch folder and loaded.
inline scene::Scene generated_office(int faces) {
  const std::filesystem::path dir = scratch("penumbra_generated_office_", std::to_string(faces));
  scene::GenerateOptions g;
  g.faces = faces;
  scene::write_generated_interior(dir / "office.json", g);
  scene::Scene s = scene::load_scene((dir / "office.json").string());
  std::filesystem::remove_all(dir);
  return s;
}

}  // namespace penumbra::test
