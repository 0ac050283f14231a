#include "output/grid.h"

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "output/photometric.h"
#include "output/probe.h"
#include "raytrace/ray_scene.h"
#include "util/error.h"
#include "util/json_path.h"

namespace penumbra::output {

namespace {
const char kAxisName[3] = {'x', 'y', 'z'};

Vec3 unit(int axis, double sign = 1) {
  Vec3 e{0, 0, 0};
  if (axis == 0) e.x = sign;
  if (axis == 1) e.y = sign;
  if (axis == 2) e.z = sign;
  return e;
}

// Nodes along a side of length `length`: the cells of size `spacing` that fit
// (at least one), centred. A relative 1e-9 keeps 1 / 0.1 from giving 9.
int nodes_along(double length, double spacing) {
  const double n = std::floor(length / spacing * (1 + 1e-9));
  return int(std::max(1.0, std::min(n, 1e9)));
}

std::string format_number(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}
}  // namespace

GridOptions parse_plane(const std::string& text) {
  const std::string rule =
      "expected AXIS=VALUE with AXIS x, y or z (facing +AXIS) or -x, -y, -z (facing -AXIS), "
      "e.g. y=0.75";
  std::string t;
  for (char c : text)
    if (c != ' ' && c != '\t') t += c;
  GridOptions o;
  std::size_t k = 0;
  if (k < t.size() && (t[k] == '-' || t[k] == '+')) {
    o.sign = t[k] == '-' ? -1 : 1;
    ++k;
  }
  if (k >= t.size()) throw OptionError(option("plane", text), rule);
  const char a = char(std::tolower((unsigned char)t[k]));
  if (a < 'x' || a > 'z') throw OptionError(option("plane", text), rule);
  o.axis = a - 'x';
  ++k;
  if (k >= t.size() || t[k] != '=') throw OptionError(option("plane", text), rule);
  ++k;
  const std::string number = t.substr(k);
  char* end = nullptr;
  o.value = std::strtod(number.c_str(), &end);
  if (number.empty() || end == number.c_str() || *end != '\0')
    throw OptionError(option("plane", text), "'" + number + "' is not a number (" + rule + ")");
  if (!std::isfinite(o.value)) throw OptionError(option("plane", text), "non-finite coordinate");
  return o;
}

IlluminanceGrid layout_grid(const scene::Scene& scene, const raytrace::RayScene& rays,
                            const GridOptions& o) {
  if (!(o.spacing > 0) || !std::isfinite(o.spacing))
    throw OptionError("spacing", "must be a positive number of metres (got " +
                                     format_number(o.spacing) + ")");
  IlluminanceGrid g;
  g.options = o;
  Vec2 lo, hi;  // the rectangle in (u, v) coordinates
  Vec3 base;    // the world point of (u, v) = (0, 0)
  if (o.face >= 0) {
    if (std::size_t(o.face) >= scene.faces.size())
      throw OptionError(option("face", std::to_string(o.face)),
                        "no such face (the scene has faces 0 to " +
                            std::to_string(scene.faces.size() - 1) + ", docs/scene-format.md)");
    const scene::Face& f = scene.faces[std::size_t(o.face)];
    g.u = f.frame.u;
    g.v = f.frame.v;
    g.normal = f.normal;
    base = f.frame.origin;
    lo = {INFINITY, INFINITY};
    hi = {-INFINITY, -INFINITY};
    for (const Vec2& q : f.local) {
      lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
      hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
    }
  } else {
    if (o.axis < 0 || o.axis > 2) throw OptionError("plane", "no plane given");
    const Bounds3 b = scene.bounds();
    const double lo_a = b.lo[o.axis], hi_a = b.hi[o.axis];
    if (o.value < lo_a || o.value > hi_a)
      throw OptionError(option("plane", std::string(o.sign < 0 ? "-" : "") + kAxisName[o.axis] +
                                            "=" + format_number(o.value)),
                        std::string("the plane lies outside the scene, whose faces span ") +
                            kAxisName[o.axis] + " from " + format_number(lo_a) + " to " +
                            format_number(hi_a));
    // u x v = the sensors' normal.
    const int ua = o.sign > 0 ? (o.axis + 1) % 3 : (o.axis + 2) % 3;
    const int va = o.sign > 0 ? (o.axis + 2) % 3 : (o.axis + 1) % 3;
    g.u = unit(ua);
    g.v = unit(va);
    g.normal = unit(o.axis, o.sign);
    base = unit(o.axis, o.value);
    lo = {b.lo[ua], b.lo[va]};
    hi = {b.hi[ua], b.hi[va]};
  }
  const double s = o.spacing;
  const int nu = nodes_along(hi.x - lo.x, s), nv = nodes_along(hi.y - lo.y, s);
  if (double(nu) * double(nv) > double(kMaxGridPoints))
    throw OptionError(option("spacing", format_number(s)),
                      "the grid would have " + format_number(double(nu) * nv) +
                          " points, more than " + std::to_string(kMaxGridPoints) +
                          ": use a larger spacing");
  g.columns = nu;
  g.rows = nv;
  const Vec2 first{lo.x + 0.5 * ((hi.x - lo.x) - (nu - 1) * s),
                   lo.y + 0.5 * ((hi.y - lo.y) - (nv - 1) * s)};
  g.origin = base + g.u * first.x + g.v * first.y;
  std::vector<char> keep(std::size_t(nu) * nv, 0);
  tbb::parallel_for(0, nv, [&](int j) {
    raytrace::set_ray_thread_flags();
    for (int i = 0; i < nu; ++i) {
      const Vec2 q{first.x + i * s, first.y + j * s};
      bool in = o.face < 0 || point_in_polygon(scene.faces[std::size_t(o.face)].local, q);
      // Inside a solid or outside the room: a ray meets the back of a face
      // first. On a face only the directions in front of it are tried (the
      // others start into the face itself), and the face itself is no hit.
      // On a face, the rays leave from a millionth of the scene in front of
      // it, so that they do not meet the face itself (the ray tracer works
      // in floats).
      const Vec3 p = base + g.u * q.x + g.v * q.y +
                     (o.face >= 0 ? g.normal * (1e-6 * scene.diameter()) : Vec3{0, 0, 0});
      for (int a = 0; a < 3 && in; ++a)
        for (double sign : {1.0, -1.0}) {
          const Vec3 d = unit(a, sign);
          if (o.face >= 0 && dot(d, g.normal) <= 1e-9) continue;
          const raytrace::Hit h = rays.intersect(p, d);
          if (h.found && h.face != o.face && dot(scene.faces[std::size_t(h.face)].normal, d) > 0) {
            in = false;
            break;
          }
        }
      keep[std::size_t(j) * nu + i] = in;
    }
  });
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      if (!keep[std::size_t(j) * nu + i]) {
        ++g.left_out;
        continue;
      }
      GridPoint p;
      p.column = i;
      p.row = j;
      p.position = g.origin + g.u * (i * s) + g.v * (j * s);
      g.points.push_back(p);
    }
  if (g.points.empty())
    throw OptionError(o.face >= 0 ? option("face", std::to_string(o.face)) : option("plane"),
                      "no grid point lies " +
                          std::string(o.face >= 0 ? "on the face" : "inside the scene") +
                          " at spacing " + format_number(s) + " m");
  return g;
}

void measure_grid(const scene::Scene& scene, const pipeline::Solution& solution,
                  IlluminanceGrid& grid) {
  IrradianceGather gather(scene, solution);
  const int face = grid.options.face;
  tbb::parallel_for(std::size_t(0), grid.points.size(), [&](std::size_t k) {
    raytrace::set_ray_thread_flags();
    GridPoint& p = grid.points[k];
    p.irradiance = gather.irradiance(p.position, grid.normal, face, k);
    p.lux = illuminance_lux(p.irradiance);
  });
}

GridSummary summarize(const IlluminanceGrid& g) {
  GridSummary s;
  s.points = g.points.size();
  s.area = g.area();
  if (g.points.empty()) return s;
  s.e_min = INFINITY;
  s.e_max = -INFINITY;
  for (int c = 0; c < 3; ++c) {
    s.h_min[c] = INFINITY;
    s.h_max[c] = -INFINITY;
  }
  double sum = 0;
  Rgb h_sum;
  for (const auto& p : g.points) {
    s.e_min = std::min(s.e_min, p.lux);
    s.e_max = std::max(s.e_max, p.lux);
    sum += p.lux;
    h_sum += p.irradiance;
    for (int c = 0; c < 3; ++c) {
      s.h_min[c] = std::min(s.h_min[c], p.irradiance[c]);
      s.h_max[c] = std::max(s.h_max[c], p.irradiance[c]);
    }
  }
  const double n = double(g.points.size());
  s.e_avg = sum / n;
  s.h_avg = h_sum * (1 / n);
  s.u0 = s.e_avg > 0 ? s.e_min / s.e_avg : 0;
  s.ud = s.e_max > 0 ? s.e_min / s.e_max : 0;
  return s;
}

std::string grid_csv(const IlluminanceGrid& g) {
  std::string out = "x,y,z,E_lux,H_r,H_g,H_b,column,row\n";
  char buf[512];
  for (const auto& p : g.points) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%d\n",
                  p.position.x, p.position.y, p.position.z, p.lux, p.irradiance[0],
                  p.irradiance[1], p.irradiance[2], p.column, p.row);
    out += buf;
  }
  return out;
}

Image grid_image(const IlluminanceGrid& g, const GridSummary& summary) {
  const int cell = std::clamp(512 / std::max(g.columns, g.rows), 1, 64);
  Image img;
  img.width = g.columns * cell;
  img.height = g.rows * cell;
  img.rgb.assign(std::size_t(img.width) * img.height * 3, 160);  // left-out nodes: grey
  const FalseColourScale scale = round_scale(summary.e_max, "lux", g.options.scale_max);
  for (const auto& p : g.points) {
    const auto c = false_colour(scale, p.lux);
    const int y0 = (g.rows - 1 - p.row) * cell, x0 = p.column * cell;
    for (int y = y0; y < y0 + cell; ++y)
      for (int x = x0; x < x0 + cell; ++x)
        std::copy(c.begin(), c.end(), &img.rgb[(std::size_t(y) * img.width + x) * 3]);
  }
  return with_legend(img, scale, "illuminance");
}

std::string grid_where(const IlluminanceGrid& g) {
  const auto& o = g.options;
  if (o.face >= 0) return "face " + std::to_string(o.face);
  return std::string("plane ") + kAxisName[o.axis] + " = " + format_number(o.value) +
         ", facing " + (o.sign < 0 ? "-" : "+") + kAxisName[o.axis];
}

std::string grid_json(const IlluminanceGrid& g, const GridSummary& s, const std::string& solution,
                      const std::string& scene_path, double seconds) {
  using nlohmann::ordered_json;
  auto vec = [](const Vec3& v) { return ordered_json::array({v.x, v.y, v.z}); };
  auto rgb = [](const Rgb& v) { return ordered_json::array({v[0], v[1], v[2]}); };
  ordered_json j;
  j["solution"] = utf8_for_display(solution);
  j["scene"] = utf8_for_display(scene_path);
  ordered_json grid;
  if (g.options.face >= 0) {
    grid["face"] = g.options.face;
    grid["plane"] = nullptr;
  } else {
    grid["face"] = nullptr;
    // Two chars, not "-" + std::string: GCC 12 misreads that as an
    // overlapping copy (-Wrestrict) when this is inlined.
    const std::string facing{g.options.sign < 0 ? '-' : '+', kAxisName[g.options.axis]};
    grid["plane"] = {{"axis", std::string(1, kAxisName[g.options.axis])},
                     {"value", g.options.value},
                     {"facing", facing}};
  }
  grid["normal"] = vec(g.normal);
  grid["origin"] = vec(g.origin);
  grid["u"] = vec(g.u);
  grid["v"] = vec(g.v);
  grid["spacing"] = g.options.spacing;
  grid["columns"] = g.columns;
  grid["rows"] = g.rows;
  grid["points"] = s.points;
  grid["left_out"] = g.left_out;
  grid["area_m2"] = s.area;
  j["grid"] = grid;
  j["illuminance_lux"] = {{"min", s.e_min}, {"average", s.e_avg}, {"max", s.e_max}};
  j["uniformity_u0"] = s.u0;
  j["diversity_ud"] = s.ud;
  j["irradiance_w_m2"] = {{"min", rgb(s.h_min)}, {"average", rgb(s.h_avg)}, {"max", rgb(s.h_max)}};
  j["photometric"] = {{"luminous_efficacy_lm_per_w", kLuminousEfficacy},
                      {"channel_weights",
                       {kLuminanceWeights[0], kLuminanceWeights[1], kLuminanceWeights[2]}},
                      {"illuminance", "E_v = 179 (0.265 H_r + 0.670 H_g + 0.065 H_b)"}};
  j["seconds"] = seconds;
  return j.dump(2) + "\n";
}

std::string grid_table(const IlluminanceGrid& g, const GridSummary& s) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "illuminance on %s\n"
                "  grid points       %zu (%d x %d, spacing %s m, %zu left out)\n"
                "  area              %s m^2\n"
                "  E_min             %s lux\n"
                "  E_avg             %s lux\n"
                "  E_max             %s lux\n"
                "  U0 = E_min/E_avg  %.3f\n"
                "  Ud = E_min/E_max  %.3f\n",
                grid_where(g).c_str(), s.points, g.columns, g.rows,
                format_number(g.options.spacing).c_str(), g.left_out,
                format_number(s.area).c_str(), format_number(s.e_min).c_str(),
                format_number(s.e_avg).c_str(), format_number(s.e_max).c_str(), s.u0, s.ud);
  return buf;
}

}  // namespace penumbra::output
