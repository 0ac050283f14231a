// Welding of nearly coincident 3-D points: each point gets the id of the
// first point seen within `distance` of it (a hash grid of cells `distance`
// wide, searched 3 x 3 x 3), so shared vertices and edges are found in
// linear time. Used by the loader's merging and by the critical-curve
// topology.
#pragma once

#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

class PointWelder {
 public:
  PointWelder(const Vec3& corner, double distance) : origin(corner), tolerance(distance) {}

  int id(const Vec3& p) {
    const Cell c = cell_of(p);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          auto it = grid.find(Cell{c.x + dx, c.y + dy, c.z + dz});
          if (it == grid.end()) continue;
          for (int id : it->second)
            if (length(points[std::size_t(id)] - p) <= tolerance) return id;
        }
    const int id = int(points.size());
    points.push_back(p);
    grid[c].push_back(id);
    return id;
  }

 private:
  struct Cell {
    std::int64_t x, y, z;
    bool operator==(const Cell&) const = default;
  };
  struct CellHash {
    std::size_t operator()(const Cell& c) const {
      std::uint64_t h = std::uint64_t(c.x) * 0x9E3779B97F4A7C15ull;
      h ^= std::uint64_t(c.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
      h ^= std::uint64_t(c.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
      return std::size_t(h);
    }
  };
  Cell cell_of(const Vec3& p) const {
    // Relative to the scene's corner, so the cell numbers stay below ~1e9.
    const double s = tolerance > 0 ? 1.0 / tolerance : 0.0;
    return {std::int64_t(std::floor((p.x - origin.x) * s)),
            std::int64_t(std::floor((p.y - origin.y) * s)),
            std::int64_t(std::floor((p.z - origin.z) * s))};
  }

  Vec3 origin;
  double tolerance;
  std::vector<Vec3> points;
  std::unordered_map<Cell, std::vector<int>, CellHash> grid;
};

}  // namespace penumbra
