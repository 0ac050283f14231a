// The furniture of the generated interiors (interior_furniture.h).
#include "scene/interior_furniture.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "scene/interior_materials.h"

namespace penumbra::scene::interior {

// --------------------------------------------------------------- furniture
namespace {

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

}  // namespace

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

namespace {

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

}  // namespace

std::vector<Item> plan_room(const Room& room, Rng rng, const CameraSpec* camera) {
  RoomPlanner planner(room, rng, camera);
  return planner.plan();
}

}  // namespace penumbra::scene::interior
