// The scene: one-sided planar polygons with materials, point lights and an
// optional camera, after loading, validation and merging (docs/conventions.md).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geometry/polygon.h"
#include "geometry/vec.h"

namespace penumbra::scene {

struct Material {
  std::string name;
  Rgb reflectance;  // rho per channel, in [0, 1)
  Rgb exitance;     // emitted radiant exitance M, W/m^2 per channel, >= 0
  bool emits() const { return exitance.max_component() > 0; }
};

// A planar, simple, one-sided polygon. Its vertices are counter-clockwise seen
// from the front (where `normal` points). Faces are numbered by their index in
// Scene::faces: the order of the polygons in the file, after merging (a merged
// polygon takes the place of its first member).
struct Face {
  std::vector<Vec3> vertices;
  Vec3 normal;  // unit
  double area = 0;
  int material = -1;
  int object = -1;     // faces of one object may be merged and conform in meshes
  std::string source;  // "file:line" of the (first) polygon it came from
  Frame frame;         // face-local 2-D frame
  std::vector<Vec2> local;                   // vertices in the frame
  std::vector<std::array<int, 3>> triangles;  // exact triangulation of the polygon
};

struct PointLight {
  Vec3 position;
  Rgb intensity;  // W/sr per channel
  std::string source;
};

struct Camera {
  Vec3 eye{0, 0, 1}, look_at{0, 0, 0}, up{0, 1, 0};
  double fov_degrees = 40;  // vertical field of view
};

struct Scene {
  std::string path;  // file it was loaded from
  std::vector<Material> materials;
  std::vector<Face> faces;
  std::vector<std::string> object_names;
  std::vector<PointLight> point_lights;
  std::optional<Camera> camera;
  std::vector<std::string> warnings;

  Bounds3 bounds() const;
  double diameter() const { return length(bounds().diagonal()); }
  const Material& material_of(int face) const { return materials[faces[face].material]; }
  bool has_light() const;
};

// A 64-bit content hash (FNV-1a) of what a solution depends on: every
// face's vertices, material and object, every material's reflectance and
// exitance, every point light. Not the camera, the file's path or its
// formatting: a scene moved, re-indented or looked at from elsewhere keeps
// its hash; one whose geometry or materials changed does not (barring a
// collision, about 2^-64 per edit).
std::uint64_t content_hash(const Scene& scene);

// The largest magnitude (metres) of a coordinate of a vertex, a point light
// or a camera: the ray tracer (Embree) works in single precision and aborts
// on rays past about 1.8e18, and at 1e15 a float already rounds to 6e7 m.
constexpr double kMaxCoordinate = 1e15;

// Throws InputError(where, ...) naming `what` unless every coordinate of p
// is finite and at most kMaxCoordinate in magnitude.
void check_coordinates(const Vec3& p, const std::string& where, const std::string& what);

// Fills in normal, area, frame, local coordinates and triangulation of a face
// from its vertices.
void finish_face(Face& face);

// Loads an OBJ (with its MTL) or a JSON scene (by extension), validates it and
// merges coplanar adjacent faces of one object. Throws InputError naming the
// file, line or face and the rule broken.
Scene load_scene(const std::string& path);

}  // namespace penumbra::scene
