// The floor plan of the generated interiors (interior_layout.h): the grid,
// its doors and windows, the shells of the rooms and the camera.
#include "scene/interior_layout.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "scene/interior_materials.h"
#include "util/union_find.h"

namespace penumbra::scene::interior {

namespace {

double half_wall(int k, int n) { return (k == 0 || k == n ? kOuterWall : kPartition) / 2; }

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

}  // namespace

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
namespace {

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

}  // namespace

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

}  // namespace penumbra::scene::interior
