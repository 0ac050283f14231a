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
#include <array>
#include <charconv>
#include <cmath>
#include <numeric>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "geometry/vec.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/rng.h"

namespace penumbra::scene {
namespace {

// ---------------------------------------------------------------- dimensions
// Metres. Rooms are kColumnWidth + [0, kColumnSpread) wide and kRowDepth +
// [0, kRowSpread) deep between wall centre lines.
constexpr double kColumnWidth = 3.6, kColumnSpread = 1.8;
constexpr double kRowDepth = 4.2, kRowSpread = 1.8;
constexpr double kCeiling = 2.8;     // floor to ceiling
constexpr double kPartition = 0.12;  // thickness of interior walls
constexpr double kOuterWall = 0.30;  // thickness of outer walls
constexpr double kDoorWidth = 0.9, kDoorHeight = 2.1;
constexpr double kSill = 0.9, kWindowHead = 2.4;
constexpr double kPanel = 0.6;         // luminaire side
constexpr double kPanelDrop = 0.06;    // gap between ceiling and luminaire top
constexpr double kPanelDepth = 0.04;   // luminaire housing height
constexpr double kPanelSpacing = 2.4;  // about one luminaire per 2.4 m each way
// Faces per room the grid is sized for: about 45 of shell and 255 of furniture.
constexpr double kFacesPerRoom = 300;

// ------------------------------------------------------------------ lights
// Luminaires: a 0.6 m LED panel of 3,600 lm emits 10,000 lm/m^2; at about
// 300 lm per radiant watt (white LED light) that is 33 W/m^2, a 4000 K white.
// The sun: a square whose solid angle seen from the building is the solar
// disc's, 6.8e-5 sr, with the exitance that gives a direct irradiance of
// kSunIrradiance at normal incidence (about 100,000 lx at the same 300 lm/W).
const Rgb kPanelExitance{33, 32, 29};
const Rgb kSunIrradiance{340, 330, 310};
constexpr double kSunSolidAngle = 6.8e-5;
constexpr double kMinSunDistance = 200;

// --------------------------------------------------------------- materials
struct MaterialSpec {
  const char* name;
  Rgb reflectance;
  Rgb exitance;
};

enum MaterialId : int {
  kWall,
  kCeilingMaterial,
  kFloorMaterial,
  kLuminaire,
  kHousing,
  kSun,
  kDeskTop,
  kMetal,
  kChairFabric,
  kLaptopBody,
  kLaptopScreen,
  kWood,
  kWhiteboard,
  kBoardFrame,
  kBookFirst,
  kMaterialCount = kBookFirst + 6,
};

// The sun's exitance is filled in by sun_exitance().
const std::array<MaterialSpec, kMaterialCount> kMaterials = {{
    {"wall", {0.72, 0.71, 0.68}, {}},
    {"ceiling", {0.80, 0.80, 0.78}, {}},
    {"floor", {0.22, 0.21, 0.20}, {}},
    {"luminaire", {0.80, 0.80, 0.80}, kPanelExitance},
    {"luminaire_housing", {0.70, 0.70, 0.70}, {}},
    {"sun", {0, 0, 0}, {}},
    {"desk_top", {0.55, 0.42, 0.28}, {}},
    {"metal", {0.30, 0.30, 0.32}, {}},
    {"chair_fabric", {0.12, 0.16, 0.30}, {}},
    {"laptop", {0.35, 0.35, 0.37}, {}},
    {"laptop_screen", {0.03, 0.03, 0.04}, {}},
    {"wood", {0.45, 0.33, 0.22}, {}},
    {"whiteboard", {0.80, 0.80, 0.80}, {}},
    {"board_frame", {0.35, 0.35, 0.36}, {}},
    {"book_red", {0.45, 0.08, 0.07}, {}},
    {"book_green", {0.10, 0.32, 0.14}, {}},
    {"book_blue", {0.08, 0.14, 0.40}, {}},
    {"book_ochre", {0.55, 0.42, 0.10}, {}},
    {"book_cream", {0.70, 0.66, 0.55}, {}},
    {"book_black", {0.08, 0.08, 0.09}, {}},
}};

// Exitance M of a Lambertian square of solid angle w that gives irradiance E
// at normal incidence: E = M w / pi.
Rgb sun_exitance() {
  const Rgb m = kSunIrradiance * (kPi / kSunSolidAngle);
  return {std::round(m[0]), std::round(m[1]), std::round(m[2])};  // whole W/m^2
}

// ---------------------------------------------------------------- objects
enum ObjectId : int {
  kFloors,
  kCeilings,
  kWalls,
  kDoors,
  kWindows,
  kLuminaires,
  kDesks,
  kDeskLegs,
  kChairs,
  kChairLegs,
  kLaptops,
  kBookcases,
  kShelves,
  kBooks,
  kBoards,
  kSunObject,
  kObjectCount,
};

const std::array<const char*, kObjectCount> kObjects = {
    "floors", "ceilings",   "walls",   "doors",     "windows", "luminaires", "desks",  "desk_legs",
    "chairs", "chair_legs", "laptops", "bookcases", "shelves", "books",      "boards", "sun"};

// ------------------------------------------------------------- randomness
double uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * rng.uniform(); }

// Centimetres: room sizes and openings are whole centimetres.
double round_cm(double x) { return std::round(x * 100) / 100; }

// An independent stream per purpose and index, so that a room's furniture
// does not depend on how many rooms came before it.
Rng stream(std::uint64_t seed, std::uint64_t purpose, std::uint64_t index = 0) {
  return Rng(Rng::mix(seed) ^ Rng::mix((purpose << 40) + index + 1));
}

// A rotation (cos, sin) from the rational parametrization of the circle,
// t = tan(angle / 2): exact arithmetic only, the same bits everywhere.
struct Turn {
  double c = 1, s = 0;
};

Turn turn_from_half_tangent(double t) {
  const double d = 1 + t * t;
  return {(1 - t * t) / d, 2 * t / d};
}

// Any angle: a half-tangent in [-1, 1) (-90 to 90 degrees) and a quarter turn.
Turn random_turn(Rng& rng) {
  Turn r = turn_from_half_tangent(uniform(rng, -1, 1));
  for (std::uint64_t q = rng.next() % 4; q > 0; --q) r = {-r.s, r.c};
  return r;
}

// ---------------------------------------------------------------- poses
// A rigid placement: world = o + ex x + ey y + ez z.
struct Pose {
  Vec3 o, ex{1, 0, 0}, ey{0, 1, 0}, ez{0, 0, 1};
  Vec3 rotate(const Vec3& p) const { return ex * p.x + ey * p.y + ez * p.z; }
  Vec3 apply(const Vec3& p) const { return o + rotate(p); }
};

Pose compose(const Pose& outer, const Pose& inner) {
  return {outer.apply(inner.o), outer.rotate(inner.ex), outer.rotate(inner.ey),
          outer.rotate(inner.ez)};
}

// Turned by `r` about the vertical: local x goes to (c, 0, -s), z to (s, 0, c).
Pose turned(const Vec3& origin, Turn r) {
  return {origin, {r.c, 0, -r.s}, {0, 1, 0}, {r.s, 0, r.c}};
}

// Tilted about local x: local y goes to (0, c, -s) (top towards -z) if `r.s`
// is positive.
Pose tilted(const Vec3& origin, Turn r) {
  return {origin, {1, 0, 0}, {0, r.c, -r.s}, {0, r.s, r.c}};
}

// --------------------------------------------------------------- geometry
// Integer micrometres: the written coordinates, so that equal points are
// equal and the writers need no floating-point formatting.
using Point = std::array<std::int64_t, 3>;

Point quantize(const Vec3& p) {
  return {std::llround(p.x * 1e6), std::llround(p.y * 1e6), std::llround(p.z * 1e6)};
}

struct Polygon {
  std::uint32_t first = 0;  // into Geometry::points
  std::uint16_t count = 0;
  std::uint8_t material = 0, object = 0;
};

// Faces of a box [lo, hi], by outward normal; each quad is counter-clockwise
// seen from outside. Corner k is (x: bit 0, y: bit 1, z: bit 2).
enum BoxFace : unsigned {
  kMinusX = 1,
  kPlusX = 2,
  kMinusY = 4,
  kPlusY = 8,
  kMinusZ = 16,
  kPlusZ = 32,
  kAllFaces = 63,
};
constexpr std::array<std::array<int, 4>, 6> kBoxFaceCorners = {{
    {0, 4, 6, 2},  // -x
    {5, 1, 3, 7},  // +x
    {0, 1, 5, 4},  // -y
    {2, 6, 7, 3},  // +y
    {0, 2, 3, 1},  // -z
    {4, 5, 7, 6},  // +z
}};

class Geometry {
 public:
  void polygon(const std::vector<Vec3>& vertices, int material, int object) {
    Polygon p;
    p.first = std::uint32_t(points.size());
    p.count = std::uint16_t(vertices.size());
    p.material = std::uint8_t(material);
    p.object = std::uint8_t(object);
    for (const Vec3& v : vertices) points.push_back(quantize(v));
    polygons.push_back(p);
  }

  // A polygon given in the (x, y) plane of `pose` (local z = 0),
  // counter-clockwise seen from local +z.
  void outline(const Pose& pose, const std::vector<Vec2>& xy, int material, int object) {
    std::vector<Vec3> v;
    for (const Vec2& p : xy) v.push_back(pose.apply({p.x, p.y, 0}));
    polygon(v, material, object);
  }

  // The faces of `mask` of the box [lo, hi] placed by `pose`. `plus_z_material`
  // (if >= 0) is the material of the +z face. A flat box (lo = hi on one axis)
  // gives a single rectangle.
  void box(const Pose& pose, const Vec3& lo, const Vec3& hi, unsigned mask, int material,
           int object, int plus_z_material = -1) {
    std::array<Vec3, 8> corner;
    for (int k = 0; k < 8; ++k)
      corner[k] = pose.apply({k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z});
    for (int f = 0; f < 6; ++f) {
      if (!(mask & (1u << f))) continue;
      std::vector<Vec3> v;
      for (int k : kBoxFaceCorners[f]) v.push_back(corner[k]);
      polygon(v, f == 5 && plus_z_material >= 0 ? plus_z_material : material, object);
    }
  }

  std::vector<Point> points;
  std::vector<Polygon> polygons;
};

// ------------------------------------------------------------ 2-D footprints
// A convex quadrilateral on the floor (x, z), for collision tests.
using Quad = std::array<Vec2, 4>;

Quad footprint(const Pose& pose, double x0, double x1, double z0, double z1) {
  Quad q;
  const std::array<Vec2, 4> local = {{{x0, z0}, {x1, z0}, {x1, z1}, {x0, z1}}};
  for (int k = 0; k < 4; ++k) {
    const Vec3 p = pose.apply({local[k].x, 0, local[k].y});
    q[k] = {p.x, p.z};
  }
  return q;
}

// Separating axis test: true if the two convex quads overlap (touching counts).
bool overlaps(const Quad& a, const Quad& b) {
  for (const Quad* q : {&a, &b}) {
    for (int k = 0; k < 4; ++k) {
      const Vec2 e = (*q)[(k + 1) % 4] - (*q)[k];
      const Vec2 axis{-e.y, e.x};
      double amin = INFINITY, amax = -INFINITY, bmin = INFINITY, bmax = -INFINITY;
      for (const Vec2& p : a) {
        amin = std::min(amin, dot(p, axis));
        amax = std::max(amax, dot(p, axis));
      }
      for (const Vec2& p : b) {
        bmin = std::min(bmin, dot(p, axis));
        bmax = std::max(bmax, dot(p, axis));
      }
      if (amax < bmin || bmax < amin) return false;
    }
  }
  return true;
}

// ------------------------------------------------------------------ layout
struct Opening {
  enum Kind { kNone, kDoor, kWindow } kind = kNone;
  double a = 0, b = 0;  // along the wall, in the wall's local x
};

// One side of a room, in its wall frame: local x along the wall (from the
// left end as seen from inside), y up, z into the room; the wall face is at
// z = 0 and the wall's other face at z = -thickness (outer walls have no
// outside face: the sun on it would light nothing inside).
struct Side {
  Pose frame;
  double length = 0;
  double thickness = 0;
  bool outer = false;
  bool owns_door = false;  // this room writes the door's reveals
  Opening opening;
};

struct Room {
  int i = 0, j = 0;
  double x0 = 0, x1 = 0, z0 = 0, z1 = 0;  // interior
  std::array<Side, 4> sides;              // west, east, north (z0), south (z1)
};

struct Layout {
  int nx = 1, nz = 1;
  std::vector<double> xs, zs;  // wall centre lines
  std::vector<Room> rooms;     // row by row: index j * nx + i
  Vec3 sun_direction;          // unit, from the building towards the sun
  std::size_t doors = 0, windows = 0;
  int camera_room = 0;
};

double half_wall(int k, int n) { return (k == 0 || k == n ? kOuterWall : kPartition) / 2; }

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  bool unite(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    parent[std::max(a, b)] = std::min(a, b);
    return true;
  }

 private:
  std::vector<std::size_t> parent;
};

// The wall frame of side `k` of the interior [x0, x1] x [z0, z1]: the normal
// n points into the room and local x = u with u x up = n.
Pose side_frame(const Room& r, int k) {
  switch (k) {
    case 0:
      return {{r.x0, 0, r.z1}, {0, 0, -1}, {0, 1, 0}, {1, 0, 0}};  // west
    case 1:
      return {{r.x1, 0, r.z0}, {0, 0, 1}, {0, 1, 0}, {-1, 0, 0}};  // east
    case 2:
      return {{r.x0, 0, r.z0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};  // north
    default:
      return {{r.x1, 0, r.z1}, {-1, 0, 0}, {0, 1, 0}, {0, 0, -1}};  // south
  }
}

double local_x(const Side& s, const Vec3& world) { return dot(world - s.frame.o, s.frame.ex); }

// The grid of about `rooms` rooms (the nearest near-square grid).
Layout plan_layout(long rooms, std::uint64_t seed) {
  Layout L;
  L.nx = std::max(1, int(std::lround(std::sqrt(double(rooms)))));
  L.nz = std::max(1, int(std::lround(double(rooms) / L.nx)));

  Rng rng = stream(seed, 1);
  L.xs.push_back(0);
  for (int i = 0; i < L.nx; ++i)
    L.xs.push_back(L.xs.back() + round_cm(kColumnWidth + kColumnSpread * rng.uniform()));
  L.zs.push_back(0);
  for (int j = 0; j < L.nz; ++j)
    L.zs.push_back(L.zs.back() + round_cm(kRowDepth + kRowSpread * rng.uniform()));

  // The sun is outside the south facade (z = max): 25 to 45 degrees up (tan
  // 0.47 to 1), 15 to 40 degrees off the facade's normal to either side.
  const double elevation = uniform(rng, 0.47, 1.0);
  const double side = uniform(rng, 0.27, 0.84) * (rng.next() % 2 ? 1 : -1);
  const Vec3 horizontal = normalize(Vec3{side, 0, 1});
  L.sun_direction = normalize(horizontal + Vec3{0, elevation, 0});

  for (int j = 0; j < L.nz; ++j)
    for (int i = 0; i < L.nx; ++i) {
      Room r;
      r.i = i;
      r.j = j;
      r.x0 = L.xs[i] + half_wall(i, L.nx);
      r.x1 = L.xs[i + 1] - half_wall(i + 1, L.nx);
      r.z0 = L.zs[j] + half_wall(j, L.nz);
      r.z1 = L.zs[j + 1] - half_wall(j + 1, L.nz);
      const std::array<bool, 4> outer = {i == 0, i == L.nx - 1, j == 0, j == L.nz - 1};
      for (int k = 0; k < 4; ++k) {
        Side& s = r.sides[k];
        s.frame = side_frame(r, k);
        s.length = k < 2 ? r.z1 - r.z0 : r.x1 - r.x0;
        s.outer = outer[k];
        s.thickness = s.outer ? kOuterWall : kPartition;
      }
      L.rooms.push_back(r);
    }

  // Doors: a random spanning tree of the partitions (every room reachable),
  // then each other partition with probability 1/4. Partition p < px are
  // between (i, j) and (i + 1, j); the others between (i, j) and (i, j + 1).
  Rng door_rng = stream(seed, 2);
  const int px = (L.nx - 1) * L.nz, pz = L.nx * (L.nz - 1);
  std::vector<int> order(std::size_t(px + pz));
  std::iota(order.begin(), order.end(), 0);
  for (std::size_t k = order.size(); k > 1; --k)
    std::swap(order[k - 1], order[std::size_t(door_rng.next() % k)]);
  auto rooms_of = [&](int p) -> std::pair<int, int> {
    if (p < px) {
      const int j = p / (L.nx - 1), i = p % (L.nx - 1);
      return {j * L.nx + i, j * L.nx + i + 1};
    }
    const int q = p - px, j = q / L.nx, i = q % L.nx;
    return {j * L.nx + i, (j + 1) * L.nx + i};
  };
  std::vector<bool> door(order.size(), false);
  UnionFind connected(L.rooms.size());
  for (int p : order) {
    auto [a, b] = rooms_of(p);
    door[std::size_t(p)] = connected.unite(std::size_t(a), std::size_t(b));
  }
  for (std::size_t p = 0; p < door.size(); ++p)
    if (door_rng.uniform() < 0.25) door[p] = true;
  for (std::size_t p = 0; p < door.size(); ++p) {
    if (!door[p]) continue;
    auto [a, b] = rooms_of(int(p));
    Room &ra = L.rooms[std::size_t(a)], &rb = L.rooms[std::size_t(b)];
    const bool along_x = int(p) < px;      // partition at x = const: door along z
    Side& sa = ra.sides[along_x ? 1 : 3];  // east or south of the first room
    Side& sb = rb.sides[along_x ? 0 : 2];  // west or north of the second
    const double start = round_cm(uniform(door_rng, 0.35, sa.length - kDoorWidth - 0.35));
    const Vec3 p0 = along_x ? Vec3{ra.x1, 0, ra.z0 + start} : Vec3{ra.x0 + start, 0, ra.z1};
    const Vec3 p1 = along_x ? p0 + Vec3{0, 0, kDoorWidth} : p0 + Vec3{kDoorWidth, 0, 0};
    for (Side* s : {&sa, &sb}) {
      const double u0 = local_x(*s, p0), u1 = local_x(*s, p1);
      s->opening = {Opening::kDoor, std::min(u0, u1), std::max(u0, u1)};
    }
    sa.owns_door = true;
    ++L.doors;
  }

  // Windows in every outer side.
  Rng window_rng = stream(seed, 3);
  for (Room& r : L.rooms)
    for (Side& s : r.sides) {
      if (!s.outer) continue;
      const double width = round_cm(std::min(2.4, 0.55 * s.length));
      const double a = round_cm((s.length - width) / 2 + uniform(window_rng, -0.15, 0.15));
      s.opening = {Opening::kWindow, a, a + width};
      ++L.windows;
    }

  L.camera_room = (L.nz - 1) * L.nx + L.nx / 2;
  return L;
}

// ------------------------------------------------------------------- shell
// A wall face of length `len`, height `h`, in its (x, y) plane, counter-
// clockwise seen from the front: one polygon, one with a door notch, or two
// around a window (split at its middle: a polygon may not have a hole).
std::vector<std::vector<Vec2>> wall_outline(double x0, double x1, double h, const Opening& o) {
  if (o.kind == Opening::kDoor)
    return {{{x0, 0},
             {o.a, 0},
             {o.a, kDoorHeight},
             {o.b, kDoorHeight},
             {o.b, 0},
             {x1, 0},
             {x1, h},
             {x0, h}}};
  if (o.kind == Opening::kWindow) {
    const double m = (o.a + o.b) / 2, s = kSill, t = kWindowHead;
    return {{{x0, 0}, {m, 0}, {m, s}, {o.a, s}, {o.a, t}, {m, t}, {m, h}, {x0, h}},
            {{m, 0}, {x1, 0}, {x1, h}, {m, h}, {m, t}, {o.b, t}, {o.b, s}, {m, s}}};
  }
  return {{{x0, 0}, {x1, 0}, {x1, h}, {x0, h}}};
}

void emit_shell(const Room& r, Geometry& g, std::size_t& luminaires) {
  // Floor (up) and ceiling (down).
  g.polygon({{r.x0, 0, r.z0}, {r.x0, 0, r.z1}, {r.x1, 0, r.z1}, {r.x1, 0, r.z0}}, kFloorMaterial,
            kFloors);
  g.polygon({{r.x0, kCeiling, r.z0},
             {r.x1, kCeiling, r.z0},
             {r.x1, kCeiling, r.z1},
             {r.x0, kCeiling, r.z1}},
            kCeilingMaterial, kCeilings);

  for (const Side& s : r.sides) {
    for (const auto& piece : wall_outline(0, s.length, kCeiling, s.opening))
      g.outline(s.frame, piece, kWall, kWalls);
    const double back = -s.thickness;
    const Opening& o = s.opening;
    if (o.kind == Opening::kWindow) {
      // Reveals through the outer wall.
      g.box(s.frame, {o.a, kSill, back}, {o.b, kSill, 0}, kPlusY, kWall, kWindows);
      g.box(s.frame, {o.a, kWindowHead, back}, {o.b, kWindowHead, 0}, kMinusY, kWall, kWindows);
      g.box(s.frame, {o.a, kSill, back}, {o.a, kWindowHead, 0}, kPlusX, kWall, kWindows);
      g.box(s.frame, {o.b, kSill, back}, {o.b, kWindowHead, 0}, kMinusX, kWall, kWindows);
    } else if (o.kind == Opening::kDoor && s.owns_door) {
      g.box(s.frame, {o.a, 0, back}, {o.a, kDoorHeight, 0}, kPlusX, kWall, kDoors);
      g.box(s.frame, {o.b, 0, back}, {o.b, kDoorHeight, 0}, kMinusX, kWall, kDoors);
      g.box(s.frame, {o.a, kDoorHeight, back}, {o.b, kDoorHeight, 0}, kMinusY, kWall, kDoors);
      g.box(s.frame, {o.a, 0, back}, {o.b, 0, 0}, kPlusY, kFloorMaterial, kDoors);
    }
  }

  // Luminaires: a grid of panels hanging kPanelDrop below the ceiling; the
  // bottom face emits, the housing around it does not.
  const double lx = r.x1 - r.x0, lz = r.z1 - r.z0;
  const int nx = std::max(1, int(std::lround(lx / kPanelSpacing)));
  const int nz = std::max(1, int(std::lround(lz / kPanelSpacing)));
  const double top = kCeiling - kPanelDrop, bottom = top - kPanelDepth;
  for (int a = 0; a < nx; ++a)
    for (int b = 0; b < nz; ++b) {
      const double cx = r.x0 + lx * (a + 0.5) / nx, cz = r.z0 + lz * (b + 0.5) / nz;
      const Pose at{{cx, 0, cz}};
      const Vec3 lo{-kPanel / 2, bottom, -kPanel / 2}, hi{kPanel / 2, top, kPanel / 2};
      g.box(at, lo, hi, kMinusY, kLuminaire, kLuminaires);
      g.box(at, lo, hi, kAllFaces & ~kMinusY, kHousing, kLuminaires);
      ++luminaires;
    }
}

// Faces emit_shell writes for a room (without writing them).
std::size_t shell_faces(const Room& r) {
  std::size_t n = 2;
  for (const Side& s : r.sides) {
    n += s.opening.kind == Opening::kWindow ? 2 : 1;
    if (s.opening.kind == Opening::kWindow) n += 4;
    if (s.opening.kind == Opening::kDoor && s.owns_door) n += 4;
  }
  const int nx = std::max(1, int(std::lround((r.x1 - r.x0) / kPanelSpacing)));
  const int nz = std::max(1, int(std::lround((r.z1 - r.z0) / kPanelSpacing)));
  return n + std::size_t(6 * nx * nz);
}

// ------------------------------------------------------------------ camera
struct CameraSpec {
  Vec3 eye, look_at;
  double fov = 75;
  Vec3 sun_spot;  // middle of the sunlit patch on the floor under the window
};

// In the middle room of the sunny (south) row: from a back corner, looking
// down across the room to the sunlit patch under its window. The room's
// first desk is put in that patch (RoomPlanner), so that its shadow is in it.
CameraSpec camera_for(const Layout& L) {
  const Room& r = L.rooms[std::size_t(L.camera_room)];
  const Side& south = r.sides[3];
  const Vec3& d = L.sun_direction;
  // The floor point whose ray to the sun leaves through the window's middle.
  const Vec3 window =
      south.frame.apply({(south.opening.a + south.opening.b) / 2, (kSill + kWindowHead) / 2, 0});
  const double t = window.y / d.y;
  CameraSpec c;
  c.sun_spot = {window.x - t * d.x, 0, window.z - t * d.z};
  c.sun_spot.x = std::clamp(c.sun_spot.x, r.x0 + 0.9, r.x1 - 0.9);
  c.sun_spot.z = std::clamp(c.sun_spot.z, r.z0 + 1.8, r.z1 - 0.9);
  // The eye in the back corner on the side the light comes from (it moves
  // away from it), a little above head height.
  const bool east = d.x > 0;
  c.eye = {east ? r.x1 - 0.35 : r.x0 + 0.35, 1.75, r.z0 + 0.35};
  c.look_at = {c.sun_spot.x + (east ? -0.1 : 0.1), 0.5, c.sun_spot.z + 0.35};
  c.fov = 75;
  return c;
}

// --------------------------------------------------------------- furniture
enum class ItemKind { kDesk, kChair, kLaptop, kBookcase, kBook, kBoard };

// One piece of furniture: what, where (pose) and its sizes; `parent` is the
// index (in the room's plan) of the item it stands on or in, which must be
// there for it to be.
struct Item {
  ItemKind kind = ItemKind::kDesk;
  int parent = -1;
  int faces = 0;
  Pose pose;
  std::array<double, 6> size{};
  int material = 0;
};

// Desk: top 30 mm thick on four 50 mm legs.
constexpr double kDeskHeight = 0.74, kDeskTopThickness = 0.03, kDeskLeg = 0.05;
constexpr int kDeskFaces = 6 + 4 * 4;
// Chair: seat 0.46 m square at 0.45 m on four legs, a back leaning 8-17 degrees.
constexpr double kSeat = 0.46, kSeatHeight = 0.45, kSeatThickness = 0.05, kChairLeg = 0.03;
constexpr double kBackWidth = 0.42, kBackHeight = 0.42, kBackThickness = 0.035;
constexpr int kChairFaces = 6 + 4 * 4 + 6;
// Laptop: base 320 x 220 x 15 mm, screen 316 x 210 x 6 mm opened 100-125 degrees.
constexpr double kLaptopWidth = 0.32, kLaptopDepth = 0.22, kLaptopBase = 0.015;
constexpr double kScreenWidth = 0.316, kScreenHeight = 0.21, kScreenThickness = 0.006;
constexpr int kLaptopFaces = 5 + 6;
// Bookcase: 18 mm boards, sides and back full height, shelves inset 10 mm.
constexpr double kBoard = 0.018, kBookcaseGap = 0.02, kShelfInset = 0.01;
// Whiteboard: 20 mm thick, leaning 7-17 degrees against a wall.
constexpr double kWhiteboardThickness = 0.02;
constexpr int kBoardFaces = 6;

int bookcase_faces(int boards) { return 8 + 2 + 3 * (boards - 1) + 1; }

void emit_desk(const Item& it, Geometry& g) {
  const double w = it.size[0], d = it.size[1];
  const double under = kDeskHeight - kDeskTopThickness;
  g.box(it.pose, {-w / 2, under, -d / 2}, {w / 2, kDeskHeight, d / 2}, kAllFaces, kDeskTop, kDesks);
  const double in = 0.04;
  for (int sx : {-1, 1})
    for (int sz : {-1, 1}) {
      const double ax = sx * (w / 2 - in), bx = sx * (w / 2 - in - kDeskLeg);
      const double az = sz * (d / 2 - in), bz = sz * (d / 2 - in - kDeskLeg);
      g.box(it.pose, {std::min(ax, bx), 0, std::min(az, bz)},
            {std::max(ax, bx), under, std::max(az, bz)}, kMinusX | kPlusX | kMinusZ | kPlusZ,
            kMetal, kDeskLegs);
    }
}

void emit_chair(const Item& it, Geometry& g) {
  const double h = kSeat / 2, under = kSeatHeight - kSeatThickness;
  g.box(it.pose, {-h, under, -h}, {h, kSeatHeight, h}, kAllFaces, kChairFabric, kChairs);
  for (int sx : {-1, 1})
    for (int sz : {-1, 1}) {
      const double ax = sx * (h - 0.02), bx = sx * (h - 0.02 - kChairLeg);
      const double az = sz * (h - 0.02), bz = sz * (h - 0.02 - kChairLeg);
      g.box(it.pose, {std::min(ax, bx), 0, std::min(az, bz)},
            {std::max(ax, bx), under, std::max(az, bz)}, kMinusX | kPlusX | kMinusZ | kPlusZ,
            kMetal, kChairLegs);
    }
  // The back pivots on its rear bottom edge, 10 mm in from the seat's rear
  // (+z) edge, leaning back: its top goes to +z, its bottom face lifts off
  // the seat except along that edge.
  const Turn lean{it.size[0], it.size[1]};
  const Pose pivot{
      {0, kSeatHeight, h - 0.01}, {1, 0, 0}, {0, lean.c, lean.s}, {0, -lean.s, lean.c}};
  g.box(compose(it.pose, pivot), {-kBackWidth / 2, 0, -kBackThickness},
        {kBackWidth / 2, kBackHeight, 0}, kAllFaces, kChairFabric, kChairs);
}

void emit_laptop(const Item& it, Geometry& g) {
  const double w = kLaptopWidth / 2, d = kLaptopDepth / 2;
  g.box(it.pose, {-w, 0, -d}, {w, kLaptopBase, d}, kAllFaces & ~kMinusY, kLaptopBody, kLaptops);
  // The screen's front-bottom edge is the base's top-rear edge; the screen
  // leans back (top to -z), its thickness behind its front face.
  const Turn open{it.size[0], it.size[1]};
  const Pose hinge = compose(Pose{{0, kLaptopBase, -d}}, tilted({}, open));
  g.box(compose(it.pose, hinge), {-kScreenWidth / 2, 0, -kScreenThickness},
        {kScreenWidth / 2, kScreenHeight, 0}, kAllFaces, kLaptopBody, kLaptops, kLaptopScreen);
}

// Heights of the bottoms of a bookcase's boards: the first on the floor, the
// last at the top.
std::vector<double> board_heights(double h, int boards) {
  std::vector<double> y;
  for (int k = 0; k < boards; ++k) y.push_back((h - kBoard) * k / (boards - 1));
  return y;
}

void emit_bookcase(const Item& it, Geometry& g) {
  const double w = it.size[0], d = it.size[1], h = it.size[2];
  const int boards = int(it.size[3]);
  // Sides: no bottom (floor), no back (wall); back panel between them.
  const unsigned side = kMinusX | kPlusX | kPlusY | kPlusZ;
  g.box(it.pose, {0, 0, 0}, {kBoard, h, d}, side, kWood, kBookcases);
  g.box(it.pose, {w - kBoard, 0, 0}, {w, h, d}, side, kWood, kBookcases);
  g.box(it.pose, {kBoard, 0, 0}, {w - kBoard, h, 0}, kPlusZ, kWood, kBookcases);
  const std::vector<double> y = board_heights(h, boards);
  for (int k = 0; k < boards; ++k) {
    const bool bottom = k == 0, top = k == boards - 1;
    // Ends touch the sides and the back touches the panel: not written.
    const unsigned mask = kPlusY | kPlusZ | (bottom ? 0u : unsigned(kMinusY));
    g.box(it.pose, {kBoard, y[k], 0}, {w - kBoard, y[k] + kBoard, top ? d : d - kShelfInset}, mask,
          kWood, kShelves);
  }
}

void emit_book(const Item& it, Geometry& g) {
  g.box(it.pose, {it.size[0], it.size[2], it.size[4]}, {it.size[1], it.size[3], it.size[5]},
        kAllFaces & ~kMinusY, it.material, kBooks);
}

void emit_board(const Item& it, Geometry& g) {
  // Local: back face at z = 0, leaning to -z (the wall), bottom-back edge
  // on the floor; `pose` already puts the top-back edge on the wall.
  const double w = it.size[0], h = it.size[1];
  g.box(it.pose, {0, 0, 0}, {w, h, kWhiteboardThickness}, kAllFaces, kBoardFrame, kBoards,
        kWhiteboard);
}

void emit_item(const Item& it, Geometry& g) {
  switch (it.kind) {
    case ItemKind::kDesk:
      emit_desk(it, g);
      break;
    case ItemKind::kChair:
      emit_chair(it, g);
      break;
    case ItemKind::kLaptop:
      emit_laptop(it, g);
      break;
    case ItemKind::kBookcase:
      emit_bookcase(it, g);
      break;
    case ItemKind::kBook:
      emit_book(it, g);
      break;
    case ItemKind::kBoard:
      emit_board(it, g);
      break;
  }
}

// The furniture plan of one room: items in priority order, placed so that
// any subset that keeps every item's parent is free of collisions.
class RoomPlanner {
 public:
  // `camera`: the camera room's camera, kept clear, whose first desk is
  // placed in the sunlit patch.
  RoomPlanner(const Room& room, Rng rng, const CameraSpec* camera)
      : room(room), rng(rng), camera(camera) {
    for (const Side& s : room.sides) {
      const Opening& o = s.opening;
      if (o.kind == Opening::kDoor)  // keep the doorway clear, 1 m into the room
        keep_out.push_back({footprint(s.frame, o.a - 0.15, o.b + 0.15, -0.01, 1.0), true});
      if (o.kind == Opening::kWindow)  // nothing tall against the window
        keep_out.push_back({footprint(s.frame, o.a - 0.05, o.b + 0.05, -0.01, 0.5), false});
    }
    if (camera) {
      const Pose at{{camera->eye.x, 0, camera->eye.z}};
      keep_out.push_back({footprint(at, -0.6, 0.6, -0.6, 0.6), true});
    }
  }

  std::vector<Item> plan() {
    const double area = (room.x1 - room.x0) * (room.z1 - room.z0);
    const int desks = std::max(1, int(area / 7));
    // Priority: a desk group, a bookcase and its first shelf of books, a
    // second desk group, a board, the rest of the books, then more.
    std::vector<std::vector<Item>> units;
    std::vector<int> unit_parent;  // unit whose head the unit's items need
    auto add = [&](std::vector<Item> unit, int parent_unit) {
      if (unit.empty()) return;
      units.push_back(std::move(unit));
      unit_parent.push_back(parent_unit);
    };
    auto desk_group = [&]() {
      std::vector<Item> u = try_desk_group();
      add(std::move(u), -2);
    };
    desk_group();
    std::vector<std::vector<Item>> books1;
    const int case1 = try_bookcase(books1, add, units);
    if (case1 >= 0 && !books1.empty()) add(std::move(books1[0]), case1);
    if (desks > 1) desk_group();
    add(try_board(), -1);
    if (case1 >= 0)
      for (std::size_t c = 1; c < books1.size(); ++c) add(std::move(books1[c]), case1);
    if (desks > 2) desk_group();
    std::vector<std::vector<Item>> books2;
    const int case2 = try_bookcase(books2, add, units);
    if (case2 >= 0)
      for (auto& b : books2) add(std::move(b), case2);
    for (int k = 3; k < desks; ++k) desk_group();

    // Flatten: -2 means "the head of this unit" (chair and laptop need the
    // desk), a unit index the head of that unit (books need their bookcase).
    std::vector<Item> items;
    std::vector<int> head(units.size(), -1);
    for (std::size_t u = 0; u < units.size(); ++u) {
      head[u] = int(items.size());
      for (std::size_t k = 0; k < units[u].size(); ++k) {
        Item it = units[u][k];
        if (unit_parent[u] == -2)
          it.parent = k == 0 ? -1 : head[u];
        else
          it.parent = unit_parent[u] >= 0 ? head[std::size_t(unit_parent[u])] : -1;
        items.push_back(it);
      }
    }
    return items;
  }

 private:
  struct Zone {
    Quad quad;
    bool blocks_all;  // false: only items against walls (windows)
  };

  bool is_free(const Quad& q, bool against_wall) const {
    for (const Vec2& p : q)
      if (p.x < room.x0 + 0.01 || p.x > room.x1 - 0.01 || p.y < room.z0 + 0.01 ||
          p.y > room.z1 - 0.01)
        return false;
    for (const Quad& t : taken)
      if (overlaps(q, t)) return false;
    for (const Zone& z : keep_out)
      if ((z.blocks_all || against_wall) && overlaps(q, z.quad)) return false;
    return true;
  }

  // A desk turned by any angle, its chair in front of it (+z, turned up to 30
  // degrees further) and, on 3 desks in 4, a laptop.
  std::vector<Item> try_desk_group() {
    for (int attempt = 0; attempt < 60; ++attempt) {
      const double w = round_cm(uniform(rng, 1.2, 1.6)), d = round_cm(uniform(rng, 0.6, 0.8));
      const Turn r = random_turn(rng);
      Vec3 centre{uniform(rng, room.x0, room.x1), 0, uniform(rng, room.z0, room.z1)};
      // The camera room's first desk: in the sun for its first 20 tries.
      if (camera && taken.empty() && attempt < 20)
        centre = camera->sun_spot + Vec3{uniform(rng, -0.3, 0.3), 0, uniform(rng, -0.3, 0.3)};
      const Pose desk = turned(centre, r);
      // The desk and the space its chair may take, 5 cm around.
      const Quad q = footprint(desk, -w / 2 - 0.05, w / 2 + 0.05, -d / 2 - 0.05, d / 2 + 0.9);
      if (!is_free(q, false)) continue;
      taken.push_back(q);
      std::vector<Item> u;
      Item it;
      it.kind = ItemKind::kDesk;
      it.pose = desk;
      it.size = {w, d};
      it.faces = kDeskFaces;
      u.push_back(it);

      // Chair: its farthest point (back top corner) is within 0.39 m of its
      // centre, so a centre 0.44 m in front of the desk and at most w/2 -
      // 0.4 to the side keeps it off the desk and inside the footprint.
      const Turn rel = turn_from_half_tangent(uniform(rng, -0.268, 0.268));
      const Vec3 seat{uniform(rng, -(w / 2 - 0.4), w / 2 - 0.4), 0, d / 2 + 0.44};
      Item chair;
      chair.kind = ItemKind::kChair;
      chair.pose = compose(desk, turned(seat, rel));
      const Turn lean = turn_from_half_tangent(uniform(rng, 0.07, 0.15));
      chair.size = {lean.c, lean.s};
      chair.faces = kChairFaces;
      u.push_back(chair);

      if (rng.uniform() < 0.75) {
        const Turn rl = turn_from_half_tangent(uniform(rng, -0.18, 0.18));
        // Base corners within 0.195 m of its centre: keep it 0.2 m inside
        // the top's edges.
        const Vec3 at{uniform(rng, -(w / 2 - 0.2), w / 2 - 0.2), kDeskHeight,
                      uniform(rng, -(d / 2 - 0.25), d / 2 - 0.2)};
        Item laptop;
        laptop.kind = ItemKind::kLaptop;
        laptop.pose = compose(desk, turned(at, rl));
        // Open 100 to 125 degrees: the screen leans back 10 to 35 degrees.
        const Turn open = turn_from_half_tangent(uniform(rng, 0.087, 0.31));
        laptop.size = {open.c, open.s};
        laptop.faces = kLaptopFaces;
        u.push_back(laptop);
      }
      return u;
    }
    return {};
  }

  // A place against a wall for an item `width` wide and `depth` deep, `gap`
  // off the wall: the side's frame moved to the item's left end.
  // In the camera room the first bookcase tries the side wall the camera
  // faces first (west if the camera is in the east corner), where its books
  // are in the picture.
  std::optional<Pose> wall_spot(double width, double gap, double depth) {
    const bool facing_wall = camera && !placed_bookcase;
    const std::size_t far_side = camera && camera->eye.x > (room.x0 + room.x1) / 2 ? 0 : 1;
    for (int attempt = 0; attempt < 40; ++attempt) {
      const std::size_t k = rng.next() % 4;
      const Side& s = room.sides[facing_wall && attempt < 20 ? far_side : k];
      if (s.length < width + 0.1) continue;
      const double x = uniform(rng, 0.05, s.length - width - 0.05);
      const Quad q = footprint(s.frame, x - 0.03, x + width + 0.03, 0.011, gap + depth + 0.03);
      if (!is_free(q, true)) continue;
      taken.push_back(q);
      return compose(s.frame, Pose{{x, 0, gap}});
    }
    return std::nullopt;
  }

  // A bookcase against a wall; its books (one list per shelf, bottom up) go
  // to `books`. Returns the unit index of the bookcase, or -1.
  template <typename Add>
  int try_bookcase(std::vector<std::vector<Item>>& books, Add& add,
                   const std::vector<std::vector<Item>>& units) {
    const double w = round_cm(uniform(rng, 0.8, 1.2)), d = round_cm(uniform(rng, 0.32, 0.38));
    const double h = round_cm(uniform(rng, 1.6, 2.1));
    const std::optional<Pose> at = wall_spot(w, kBookcaseGap, d);
    if (!at) return -1;
    placed_bookcase = true;
    const int boards = std::max(3, int((h - kBoard) / 0.36) + 1);
    Item bc;
    bc.kind = ItemKind::kBookcase;
    bc.pose = *at;
    bc.size = {w, d, h, double(boards)};
    bc.faces = bookcase_faces(boards);
    add(std::vector<Item>{bc}, -1);
    const int unit = int(units.size()) - 1;

    const std::vector<double> y = board_heights(h, boards);
    for (int k = 0; k + 1 < boards; ++k) {
      const double floor = y[k] + kBoard, clear = y[k + 1] - floor;
      std::vector<Item> shelf;
      const double end = kBoard + (w - 2 * kBoard) * uniform(rng, 0.55, 0.95);
      double x = kBoard + 0.004;
      while (true) {
        if (rng.uniform() < 0.1) x += uniform(rng, 0.03, 0.15);                 // an empty stretch
        const double t = std::round(uniform(rng, 0.018, 0.055) * 1000) / 1000;  // whole mm
        if (x + t > std::min(end, w - kBoard - 0.004)) break;
        const double bh = clear * uniform(rng, 0.62, 0.92);
        const double bd = std::min(d - 0.04, uniform(rng, 0.14, 0.24));
        const double front = d - kShelfInset - uniform(rng, 0.002, 0.02);
        Item book;
        book.kind = ItemKind::kBook;
        book.pose = *at;
        book.size = {x, x + t, floor, floor + bh, front - bd, front};
        book.material = kBookFirst + int(rng.next() % 6);
        book.faces = 5;
        shelf.push_back(book);
        x += t + uniform(rng, 0.003, 0.009);
      }
      books.push_back(std::move(shelf));
    }
    return unit;
  }

  // A whiteboard leaning against a wall: its top-back edge on the wall, its
  // bottom-back edge on the floor, 7 to 17 degrees off the vertical.
  std::vector<Item> try_board() {
    const double w = round_cm(uniform(rng, 0.9, 1.5)), h = round_cm(uniform(rng, 0.8, 1.2));
    const Turn lean = turn_from_half_tangent(uniform(rng, 0.06, 0.15));
    const double foot = h * lean.s;  // bottom-back edge this far from the wall
    const std::optional<Pose> at = wall_spot(w, 0, foot + kWhiteboardThickness);
    if (!at) return {};
    Item b;
    b.kind = ItemKind::kBoard;
    b.pose = compose(*at, tilted({0, 0, foot}, lean));
    b.size = {w, h};
    b.faces = kBoardFaces;
    return {b};
  }

  const Room& room;
  Rng rng;
  const CameraSpec* camera;
  bool placed_bookcase = false;
  std::vector<Quad> taken;
  std::vector<Zone> keep_out;
};

// ----------------------------------------------------------------- writers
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

Rgb exitance_of(int m) { return m == kSun ? sun_exitance() : kMaterials[std::size_t(m)].exitance; }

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
      append_micrometres(s, q[0]);
      s += ", ";
      append_micrometres(s, q[1]);
      s += ", ";
      append_micrometres(s, q[2]);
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

struct PointHash {
  std::size_t operator()(const Point& p) const {
    std::uint64_t h = Rng::mix(std::uint64_t(p[0]));
    h = Rng::mix(h ^ std::uint64_t(p[1]));
    return std::size_t(Rng::mix(h ^ std::uint64_t(p[2])));
  }
};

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
        append_micrometres(v, q[0]);
        v += ' ';
        append_micrometres(v, q[1]);
        v += ' ';
        append_micrometres(v, q[2]);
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

}  // namespace

GeneratedInterior generate_interior(const GenerateOptions& options, const std::string& obj_stem) {
  if (options.faces < kMinGeneratedFaces || options.faces > kMaxGeneratedFaces)
    throw InputError("--faces", "face count " + std::to_string(options.faces) + " outside [" +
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
      RoomPlanner planner(L.rooms[k], stream(options.seed, 4, k),
                          int(k) == L.camera_room ? &camera : nullptr);
      plans.push_back(planner.plan());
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
