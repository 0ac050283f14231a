// Private declarations shared by the scene module's loaders (load.cpp,
// obj_loader.cpp, json_loader.cpp), its validation rules (validate.cpp) and
// the merging of coplanar adjacent faces (merge.cpp). Not part of the module's
// interface: other modules include scene/scene.h only.
//
// The loaders append to a Scene whose faces are "raw": only vertices,
// material, object and source are set. Every raw polygon has passed
// validate_polygon. merge_coplanar_faces then merges, canonicalizes and
// finishes them (docs/scene-format.md describes the whole contract).
#pragma once

#include <string>
#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::scene {

// Tolerances, each relative to a size so that a scene in millimetres and the
// same scene in metres are accepted and merged alike (docs/scene-format.md).
//
// A polygon is planar if no vertex is further than this times the polygon's
// diameter from its Newell plane (through the vertex mean). 1e-5 leaves room
// for coordinates written with about 6 significant digits and rejects the
// Cornell box's red wall (a vertex 0.8 mm off its plane: 1e-3 of its diameter).
constexpr double kPlanarityTolerance = 1e-5;
// A polygon has zero area if its area is at most this times its diameter^2.
constexpr double kZeroAreaTolerance = 1e-12;
// Two vertices are the same point (for shared edges) if they are within this
// times the scene diameter; a vertex is on the segment joining its neighbours
// (and is removed) if it is within this times its polygon's diameter of it.
constexpr double kWeldTolerance = 1e-9;

// Reads an OBJ file (and the MTL files it names) and appends its materials,
// objects and raw faces to `scene`, in file order. Throws InputError.
void read_obj(const std::string& path, Scene& scene);

// Reads a glTF 2.0 file (.gltf text with its buffers, or .glb binary when
// `binary`) into `scene`: materials first, then the triangles of the
// default scene's nodes in depth-first order (gltf_loader.cpp). Throws
// InputError.
void read_gltf(const std::string& path, Scene& scene, bool binary);

// Reads a JSON scene file (and the OBJ it may include, whose faces come
// first) into `scene`. Unknown keys become warnings. Throws InputError.
void read_json(const std::string& path, Scene& scene);

// Index of the object named `name`, added if new.
int add_object(Scene& scene, const std::string& name);
// Index of the material named `name`, or -1.
int find_material(const Scene& scene, const std::string& name);

// Whole contents of a file; InputError(where_if_missing, ...) if it cannot be
// read. `where` defaults to the path itself.
std::string read_text_file(const std::string& path, const std::string& where = "");

// Validation rules. Each throws InputError(where, rule) naming the rule.
// Polygon: >= 3 finite vertices, >= 3 distinct, area > 0, planar, simple.
void validate_polygon(const std::vector<Vec3>& vertices, const std::string& where);
// Reflectance finite and in [0, 1] per channel (a channel of exactly 1 adds
// a warning to `warnings`: solve refuses a closed set of such faces,
// pipeline/closure.h); exitance finite and >= 0.
void validate_material(const Material& material, const std::string& reflectance_where,
                       const std::string& exitance_where, std::vector<std::string>& warnings);
// Finite position, finite intensity >= 0.
void validate_point_light(const PointLight& light, const std::string& where);
// Non-zero view direction, up not parallel to it, fov in (0, 180).
void validate_camera(const Camera& camera, const std::string& where);
// The scene as a whole: at least one polygon, and some light (a face whose
// material emits, or a point light).
void validate_scene(const Scene& scene);

// Merges the faces of one object that are coplanar, share an edge and have
// the same material (docs/scene-format.md, "Merging"), canonicalizes every
// face and calls finish_face on it. Expects raw, validated faces.
void merge_coplanar_faces(Scene& scene);

// Canonical form of a polygon: each vertex within kWeldTolerance * polygon
// diameter of the straight segment joining its neighbours (strictly between
// them) removed, never below 3 vertices, then the list rotated to start at the
// lexicographically smallest vertex (x, then y, then z). Equal cyclic
// sequences give bitwise equal results whatever their starting vertex.
std::vector<Vec3> canonical_polygon(std::vector<Vec3> vertices);

}  // namespace penumbra::scene
