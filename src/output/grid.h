// Illuminance on a regular grid of points, the figures a lighting designer
// reports for a work plane or a surface (EN 12464-1 style): E_min, E_avg,
// E_max and the uniformity U0 = E_min / E_avg. The irradiance at each point is
// gathered from the solution as `probe` gathers it (IrradianceGather: the
// exact direct light plus the interreflected light of the solution), and
// converted to lux by output/photometric.h.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "output/false_colour.h"
#include "output/image.h"
#include "scene/scene.h"
#include "pipeline/solution.h"

namespace penumbra::output {

struct GridOptions {
  // A work plane: coordinate `axis` (0 x, 1 y, 2 z) equal to `value`, the
  // sensors facing +axis (sign 1) or -axis (sign -1), over the scene's
  // bounding box; or a face of the scene (face >= 0), the sensors facing its
  // front.
  int axis = -1;
  double value = 0;
  int sign = 1;
  int face = -1;
  double spacing = 0;  // metres between neighbouring points
  // Top of the picture's scale in lux (0: E_max rounded up, round_scale).
  double scale_max = 0;
};

// "y=0.75" (sensors facing +y) or "-y=2.4" (facing -y); throws OptionError
// naming the option plane and the form expected.
GridOptions parse_plane(const std::string& text);

struct GridPoint {
  Vec3 position;
  int column = 0, row = 0;
  Rgb irradiance;  // W/m^2
  double lux = 0;
};

struct IlluminanceGrid {
  GridOptions options;
  Vec3 origin;     // the point of column 0, row 0
  Vec3 u, v, normal;  // unit: along the columns, along the rows, the sensors' normal (u x v)
  int columns = 0, rows = 0;
  std::vector<GridPoint> points;  // kept points, by row then column
  std::size_t left_out = 0;       // grid nodes off the face or inside no room
  double cell_area() const { return options.spacing * options.spacing; }
  double area() const { return double(points.size()) * cell_area(); }
};

// The most points a grid may have (each costs a gather over the whole mesh).
inline constexpr std::size_t kMaxGridPoints = 1000000;

// Lays the grid out (docs/usage.md, grid): points `spacing` apart at the
// centres of square cells, centred on the plane's rectangle within the
// scene's bounds or on the face's bounding rectangle in its frame. A node is
// kept where no ray from it along +-x, +-y, +-z (on a face: those of them in
// front of the face) first meets the back of a face (it would be inside a
// solid, under a box standing on the floor, or outside the room), and on a
// face where it lies inside the polygon. Throws InputError for a plane outside the scene's
// bounds, a face index out of range, too many points or none kept.
IlluminanceGrid layout_grid(const scene::Scene& scene, const raytrace::RayScene& rays,
                            const GridOptions& options);

// Fills every point's irradiance and illuminance from the solution
// (in parallel, the same bits for any thread count).
void measure_grid(const scene::Scene& scene, const pipeline::Solution& solution,
                  IlluminanceGrid& grid);

struct GridSummary {
  std::size_t points = 0;
  double area = 0;  // m^2: points x spacing^2
  double e_min = 0, e_avg = 0, e_max = 0;  // lux
  double u0 = 0;    // E_min / E_avg (0 where E_avg is 0)
  double ud = 0;    // E_min / E_max
  Rgb h_min, h_avg, h_max;  // W/m^2 per channel
};
GridSummary summarize(const IlluminanceGrid& grid);

// Header x,y,z,E_lux,H_r,H_g,H_b,column,row; one row per kept point.
std::string grid_csv(const IlluminanceGrid& grid);
// The grid seen from the side its sensors face, columns to the right and
// rows up, a square of pixels per point (left-out nodes grey), in false
// colour with a legend in lux.
Image grid_image(const IlluminanceGrid& grid, const GridSummary& summary);
// The summary as JSON (docs/usage.md lists its keys).
std::string grid_json(const IlluminanceGrid& grid, const GridSummary& summary,
                      const std::string& solution, const std::string& scene_path,
                      double seconds);
// The summary as a table for the terminal.
std::string grid_table(const IlluminanceGrid& grid, const GridSummary& summary);
// A description of where the grid lies ("plane y = 0.75, facing +y", "face 3").
std::string grid_where(const IlluminanceGrid& grid);

}  // namespace penumbra::output
