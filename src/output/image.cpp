#include "output/image.h"

#include <stb/stb_image.h>
#include <stb/stb_image_write.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "geometry/polygon.h"
#include "output/false_colour.h"
#include "output/photometric.h"
#include "util/atomic_file.h"
#include "util/rng.h"

namespace penumbra::output {

scene::Camera default_camera(const scene::Scene& scene) {
  if (scene.camera) return *scene.camera;
  Bounds3 b = scene.bounds();
  Vec3 c = (b.lo + b.hi) * 0.5;
  double r = 0.5 * length(b.diagonal());
  scene::Camera cam;
  cam.look_at = c;
  cam.up = {0, 1, 0};
  cam.fov_degrees = 40;
  cam.eye = c + normalize(Vec3{0.3, 0.4, 1.0}) * (r / std::tan(0.5 * 40 * kPi / 180) * 1.1);
  return cam;
}

namespace {
// An 8-bit sRGB code back to linear.
double from_srgb8(unsigned char code) {
  const double c = code / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

std::array<unsigned char, 3> false_colour_of(const FalseColourScale& scale, double value, bool seen) {
  if (!seen) return {0, 0, 0};
  return false_colour(scale, value);
}

// Distance from p to the nearest edge of the element (in the face plane).
double distance_to_element_edges(const mesh::Mesh& m, int e, const Vec3& p) {
  const auto& el = m.elements[e];
  double d = INFINITY;
  for (int k = 0; k < 3; ++k) {
    Vec3 a = m.vertices[el.v[k]].position, b = m.vertices[el.v[(k + 1) % 3]].position;
    Vec3 ab = b - a;
    double t = std::clamp(dot(p - a, ab) / std::max(length_squared(ab), 1e-300), 0.0, 1.0);
    d = std::min(d, length(p - (a + ab * t)));
  }
  return d;
}
}  // namespace

Image render(const scene::Scene& scene, const raytrace::RayScene& rays,
             const RadiosityField& field, const RenderOptions& o) {
  scene::Camera cam = o.camera ? *o.camera : default_camera(scene);
  Vec3 w = normalize(cam.look_at - cam.eye);
  Vec3 u = normalize(cross(w, cam.up));
  Vec3 v = cross(u, w);
  double tan_half = std::tan(0.5 * cam.fov_degrees * kPi / 180);
  double aspect = double(o.width) / o.height;
  double exposure = o.exposure > 0 ? o.exposure : auto_exposure(scene, field.solution());
  const mesh::Mesh& mesh = field.solution().mesh;
  // World size of one pixel at unit distance, for overlay line widths.
  double pixel_angle = 2 * tan_half / o.height;

  // Critical segments per face, for the overlay.
  std::vector<std::vector<const discontinuity::CriticalSegment*>> critical(scene.faces.size());
  if (o.overlay_critical)
    for (const auto& c : field.solution().critical)
      if (c.face >= 0 && std::size_t(c.face) < critical.size()) critical[c.face].push_back(&c);

  const bool false_colour = o.false_colour != FalseColour::kNone;
  const bool lux = o.false_colour == FalseColour::kIlluminance;
  Image img;
  img.width = o.width;
  img.height = o.height;
  img.rgb.assign(std::size_t(o.width) * o.height * 3, 0);
  img.linear.assign(std::size_t(o.width) * o.height * 3, 0.0f);
  // False colour: the pixel's mean photometric value, and whether most of its
  // samples saw a face that does not emit (those set the automatic scale).
  std::vector<double> value(false_colour ? std::size_t(o.width) * o.height : 0, 0.0);
  std::vector<char> reflector(value.size(), 0), front(value.size(), 0);
  std::vector<double> overlay_blue(std::size_t(o.width) * o.height, 0.0), overlay_crit(overlay_blue.size(), 0.0);
  std::vector<Rgb> colour(overlay_blue.size());
  const int k = std::max(1, o.samples_per_side);
  tbb::parallel_for(0, o.height, [&](int y) {
    raytrace::set_ray_thread_flags();
    Rng rng(Rng::mix(0xC0FFEEULL + std::uint64_t(y)));
    for (int x = 0; x < o.width; ++x) {
      Rgb sum;
      double photometric = 0;
      int reflecting = 0, front_hits = 0;
      double overlay = 0, overlay_red = 0;
      for (int sy = 0; sy < k; ++sy)
        for (int sx = 0; sx < k; ++sx) {
          double px = (x + (sx + rng.uniform()) / k) / o.width;
          double py = (y + (sy + rng.uniform()) / k) / o.height;
          Vec3 dir = w + u * ((2 * px - 1) * tan_half * aspect) + v * ((1 - 2 * py) * tan_half);
          raytrace::Hit hit = rays.intersect(cam.eye, dir);
          if (!hit.found) continue;
          const scene::Face& f = scene.faces[hit.face];
          if (dot(f.normal, dir) >= 0) continue;  // back side: one-sided, shows black
          // Snap the float hit point onto the face's plane.
          Vec3 p = hit.point - f.normal * f.frame.height(hit.point);
          basis::Location at = field.locate(hit.face, p);
          const Rgb b = field.radiosity(at);
          sum += b;
          if (false_colour) {
            ++front_hits;
            photometric += lux ? illuminance_lux(field.irradiance(at)) : luminance_cd_m2(b);
            if (!scene.material_of(hit.face).emits()) ++reflecting;
          }
          double width = 0.8 * pixel_angle * hit.t;
          if (o.overlay_mesh && at.element >= 0) {
            if (distance_to_element_edges(mesh, at.element, p) < width) overlay += 1;
          }
          if (!critical[hit.face].empty()) {
            Vec2 q = f.frame.to_local(p);
            for (const auto* c : critical[hit.face])
              if (distance_to_segment(q, c->a, c->b) < 1.2 * width) {
                overlay_red += 1;
                break;
              }
          }
        }
      const std::size_t i = std::size_t(y) * o.width + x;
      // The mean over the samples (the EXR's linear values); for k a power
      // of two (the default 2) mean * exposure is the same double as
      // sum * (exposure / k^2).
      for (int ch = 0; ch < 3; ++ch) img.linear[i * 3 + std::size_t(ch)] = float(sum[ch] / double(k * k));
      colour[i] = sum * (exposure / (k * k));
      overlay_blue[i] = overlay / (k * k);
      overlay_crit[i] = overlay_red / (k * k);
      if (false_colour) {
        value[i] = photometric / (k * k);
        reflector[i] = 2 * reflecting > k * k;
        front[i] = front_hits > 0;
      }
    }
  });
  FalseColourScale scale;
  if (false_colour) {
    std::vector<double> seen;
    for (std::size_t i = 0; i < value.size(); ++i)
      if (reflector[i]) seen.push_back(value[i]);
    double p99 = 0;
    if (!seen.empty()) {
      const std::size_t at = std::min(seen.size() - 1, std::size_t(0.99 * double(seen.size())));
      std::nth_element(seen.begin(), seen.begin() + std::ptrdiff_t(at), seen.end());
      p99 = seen[at];
    }
    scale = round_scale(p99, lux ? "lux" : "cd/m2", o.scale_max);
  }
  for (std::size_t i = 0; i < colour.size(); ++i) {
    unsigned char* out = &img.rgb[i * 3];
    double lin[3];
    if (false_colour) {
      // A pixel that saw no front side stays black; the map is a display
      // colour, taken back to linear for the overlays' blend.
      const auto c = false_colour_of(scale, value[i], front[i] != 0);
      for (int ch = 0; ch < 3; ++ch) lin[ch] = from_srgb8(c[ch]);
    } else {
      for (int ch = 0; ch < 3; ++ch) lin[ch] = display_linear(colour[i][ch]);
    }
    const double a = overlay_blue[i], red = overlay_crit[i];
    for (int ch = 0; ch < 3; ++ch) {
      // Mesh lines in dark blue, blended by pixel coverage.
      const double line[3] = {0.02, 0.05, 0.35};
      double l = lin[ch] * (1 - a) + line[ch] * a;
      // Critical curves in red, as in Heckbert's figure 14.
      const double crit[3] = {1.0, 0.0, 0.0};
      l = l * (1 - red) + crit[ch] * red;
      out[ch] = to_srgb8(l);
    }
  }
  if (false_colour)
    return with_legend(img, scale, lux ? "illuminance" : "luminance");
  return img;
}

void write_png(const std::filesystem::path& path, const Image& img) {
  std::string bytes;
  auto append = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), std::size_t(size));
  };
  if (!stbi_write_png_to_func(append, &bytes, img.width, img.height, 3, img.rgb.data(),
                              img.width * 3))
    throw std::runtime_error(path.string() + ": PNG encoding failed");
  write_bytes_atomically(path, bytes);
}

Image read_png(const std::filesystem::path& path) {
  int w = 0, h = 0, c = 0;
  unsigned char* data = stbi_load(path.string().c_str(), &w, &h, &c, 3);
  if (!data) throw std::runtime_error(path.string() + ": cannot read PNG");
  Image img;
  img.width = w;
  img.height = h;
  img.rgb.assign(data, data + std::size_t(w) * h * 3);
  stbi_image_free(data);
  return img;
}

}  // namespace penumbra::output
