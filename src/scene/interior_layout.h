// The generated interiors' floor plan: the grid of rooms with their doors
// and windows, the shell of each room (floor, ceiling, walls with their
// openings, luminaires), and the camera.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "scene/interior_geometry.h"

namespace penumbra::scene::interior {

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

struct CameraSpec {
  Vec3 eye, look_at;
  double fov = 75;
  Vec3 sun_spot;  // middle of the sunlit patch on the floor under the window
};

// The grid of about `rooms` rooms (the nearest near-square grid).
Layout plan_layout(long rooms, std::uint64_t seed);

// Writes the shell of room `r` into `g`; adds its luminaires to `luminaires`.
void emit_shell(const Room& r, Geometry& g, std::size_t& luminaires);

// Faces emit_shell writes for a room (without writing them).
std::size_t shell_faces(const Room& r);

// In the middle room of the sunny (south) row: from a back corner, looking
// down across the room to the sunlit patch under its window.
CameraSpec camera_for(const Layout& L);

}  // namespace penumbra::scene::interior
