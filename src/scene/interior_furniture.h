// The furniture of the generated interiors: the items (desks, chairs,
// laptops, bookcases, books, boards), each room's plan of them placed without
// collisions, and their polygons.
#pragma once

#include <array>
#include <vector>

#include "scene/interior_geometry.h"
#include "scene/interior_layout.h"

namespace penumbra::scene::interior {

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

// Writes the polygons of `it` into `g`.
void emit_item(const Item& it, Geometry& g);

// The furniture plan of `room`: items in priority order, placed so that any
// subset that keeps every item's parent is free of collisions. `camera`: the
// camera room's camera, kept clear, whose first desk is placed in the sunlit
// patch; null for the other rooms.
std::vector<Item> plan_room(const Room& room, Rng rng, const CameraSpec* camera);

}  // namespace penumbra::scene::interior
