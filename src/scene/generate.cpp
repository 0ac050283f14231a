// The generator of furnished office interiors (generate.h; the scene it makes
// is described in docs/scene-format.md, "Generated interiors").
//
// Steps: (1) the grid: how many rooms N asks for, their widths and depths,
// the doors (a random spanning tree of the partitions plus some more) and the
// windows (every outer wall); (2) the shell of every room: floor, ceiling,
// walls with their openings, door and window reveals, luminaires;
// (3) a furniture plan per room, placed without collisions: desk groups,
// bookcases and their books, a leaning board, each item with its face count;
// (4) the face budget N - shell is spent round robin over the rooms' plans
// (the first item of every room, then the second, ...), so every room gets
// its most important furniture first and the total lands a few faces under
// N; (5) the polygons are written grouped by object.
//
// Where: (1), (2) and the camera in interior_layout.cpp, (3) in
// interior_furniture.cpp, (5) in interior_writer.cpp, the vocabulary they
// share (dimensions, random streams, poses, the polygon store, materials) in
// interior_geometry.h and interior_materials.h; this file sizes the grid,
// spends the budget (4) and places the sun.
//
// The rules that keep every face valid and the count exact:
//  - no hidden face is written (the bottom of a box on the floor, the top of a
//    leg under a desk, the ends of a shelf between its sides): such a face
//    would coincide with the face it rests on;
//  - a box's vertical faces share their (x, z) corners, rounded once, between
//    top and bottom, and its horizontal faces share one y, so rounding to
//    micrometres keeps them exactly planar; the tilted boxes (boards, laptop
//    screens, chair backs) are big enough that rounding stays far inside the
//    loader's planarity tolerance;
//  - faces of one object that are coplanar never share an edge, except the
//    two pieces of a wall around a window, which form a ring that the
//    loader's merge rejects (docs/scene-format.md, "Merging"); so nothing
//    merges and the number of polygons written is the loaded face count;
//  - there are few object names (the loader finds an object by a linear
//    search, once per JSON polygon).
#include "scene/generate.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "geometry/vec.h"
#include "scene/interior_furniture.h"
#include "scene/interior_geometry.h"
#include "scene/interior_layout.h"
#include "scene/interior_materials.h"
#include "scene/interior_writer.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/rng.h"

namespace penumbra::scene {

using namespace interior;

GeneratedInterior generate_interior(const GenerateOptions& options, const std::string& obj_stem) {
  if (options.faces < kMinGeneratedFaces || options.faces > kMaxGeneratedFaces)
    throw OptionError("faces", "face count " + std::to_string(options.faces) + " outside [" +
                                   std::to_string(kMinGeneratedFaces) + ", " +
                                   std::to_string(kMaxGeneratedFaces) + "]");
  GeneratedInterior out;
  GenerateStats& st = out.stats;

  // The grid, the camera and the furniture plans; if the plans cannot hold
  // N faces (a small N, whose rooms are few and all windowed), more rooms.
  Layout L;
  CameraSpec camera;
  std::size_t shell = 0;
  std::vector<std::vector<Item>> plans;
  for (long rooms = std::max(1L, std::lround(double(options.faces) / kFacesPerRoom));; ++rooms) {
    L = plan_layout(rooms, options.seed);
    camera = camera_for(L);
    shell = 1;  // the sun
    for (const Room& r : L.rooms) shell += shell_faces(r);
    plans.clear();
    std::size_t capacity = shell;
    for (std::size_t k = 0; k < L.rooms.size(); ++k) {
      plans.push_back(plan_room(L.rooms[k], stream(options.seed, 4, k),
                                int(k) == L.camera_room ? &camera : nullptr));
      for (const Item& it : plans.back()) capacity += std::size_t(it.faces);
    }
    if (capacity >= options.faces) break;
  }
  st.rooms_x = L.nx;
  st.rooms_z = L.nz;
  st.doors = L.doors;
  st.windows = L.windows;
  st.ceiling_height = kCeiling;

  // The budget spent round robin over the plans.
  std::int64_t budget = std::int64_t(options.faces) - std::int64_t(shell);
  std::vector<std::vector<bool>> chosen(plans.size());
  std::size_t longest = 0;
  for (std::size_t k = 0; k < plans.size(); ++k) {
    chosen[k].assign(plans[k].size(), false);
    longest = std::max(longest, plans[k].size());
  }
  for (std::size_t p = 0; p < longest && budget > 0; ++p)
    for (std::size_t k = 0; k < plans.size(); ++k) {
      if (p >= plans[k].size()) continue;
      const Item& it = plans[k][p];
      if (it.parent >= 0 && !chosen[k][std::size_t(it.parent)]) continue;
      if (it.faces > budget) continue;
      chosen[k][p] = true;
      budget -= it.faces;
    }

  Geometry g;
  for (std::size_t k = 0; k < L.rooms.size(); ++k) {
    emit_shell(L.rooms[k], g, st.luminaires);
    for (std::size_t p = 0; p < plans[k].size(); ++p) {
      if (!chosen[k][p]) continue;
      const Item& it = plans[k][p];
      emit_item(it, g);
      switch (it.kind) {
        case ItemKind::kDesk:
          ++st.desks;
          break;
        case ItemKind::kChair:
          ++st.chairs;
          break;
        case ItemKind::kLaptop:
          ++st.laptops;
          break;
        case ItemKind::kBookcase:
          ++st.bookcases;
          break;
        case ItemKind::kBook:
          ++st.books;
          break;
        case ItemKind::kBoard:
          ++st.boards;
          break;
      }
    }
  }

  // The sun: a square facing the building, far enough that its light is
  // nearly parallel over any room (at least 4 building diagonals away), as
  // large as the solar disc seen from there.
  const Vec3 lo{-kOuterWall / 2, 0, -kOuterWall / 2};
  const Vec3 hi{L.xs.back() + kOuterWall / 2, kCeiling, L.zs.back() + kOuterWall / 2};
  const double distance = std::max(kMinSunDistance, 4 * length(hi - lo));
  const Vec3 centre = (lo + hi) * 0.5 + L.sun_direction * distance;
  const double half = distance * std::sqrt(kSunSolidAngle) / 2;
  const Vec3 e1 = normalize(cross(Vec3{0, 1, 0}, L.sun_direction));
  const Vec3 e2 = cross(e1, L.sun_direction);  // e1 x e2 = -sun_direction: faces the building
  g.polygon({centre - e1 * half - e2 * half, centre + e1 * half - e2 * half,
             centre + e1 * half + e2 * half, centre - e1 * half + e2 * half},
            kSun, kSunObject);

  std::vector<bool> used(kMaterialCount, false);
  for (const Polygon& p : g.polygons) used[p.material] = true;
  st.faces = g.polygons.size();
  for (const Polygon& p : g.polygons) st.emitters += !exitance_of(p.material).is_zero();

  if (options.format == GeneratedFormat::kInline)
    write_inline(g, used, camera, out);
  else
    write_obj(g, used, camera, obj_stem, options.seed, options.faces, out);
  return out;
}

GenerateStats write_generated_interior(const std::filesystem::path& json_path,
                                       const GenerateOptions& options) {
  const std::string stem = json_path.stem().string();
  GeneratedInterior g = generate_interior(options, stem);
  const std::filesystem::path folder = json_path.parent_path();
  if (!folder.empty()) std::filesystem::create_directories(folder);
  if (options.format == GeneratedFormat::kObj) {
    write_bytes_atomically(folder / (stem + ".mtl"), g.mtl);
    write_bytes_atomically(folder / (stem + ".obj"), g.obj);
  }
  write_bytes_atomically(json_path, g.json);
  return g.stats;
}

}  // namespace penumbra::scene
