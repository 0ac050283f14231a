// Pictures of a solution: a ray-cast pinhole camera over b(x), with exposure
// and sRGB, or in false colour with a legend (luminance or illuminance), and
// optional mesh and critical-curve overlays; written as PNG (stb_image_write),
// and the linear values behind it as OpenEXR.
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

#include "output/field.h"
#include "raytrace/ray_scene.h"

namespace penumbra::output {

// What a false-colour picture shows, in photometric units
// (output/photometric.h): the luminance of the surfaces seen (cd/m^2, from
// b(x)) or the illuminance on them (lux, from H interpolated by the basis
// between its collocation points).
enum class FalseColour { kNone, kLuminance, kIlluminance };

struct RenderOptions {
  int width = 512, height = 512;
  int samples_per_side = 2;  // stratified samples per pixel: this squared
  std::optional<scene::Camera> camera;  // default: the scene's, else a view of its bounds
  double exposure = 0;                  // multiplier on W/m^2; 0 = automatic
  bool overlay_mesh = false;
  bool overlay_critical = false;
  FalseColour false_colour = FalseColour::kNone;
  // Top of the false-colour scale (lux or cd/m^2); 0: the 99th percentile of
  // the pixels that see a non-emitting face, rounded up (round_scale).
  double scale_max = 0;
};

struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;  // 8-bit sRGB, row-major from the top
  // The same pixels before tone mapping: per pixel R, G, B, the mean of b(x)
  // (W/m^2) over its samples, a sample that sees nothing or a back side
  // counting 0; no exposure, no overlays. What image.exr holds.
  std::vector<float> linear;
};

scene::Camera default_camera(const scene::Scene& scene);
// In false colour the picture is `width` × `height` with the legend panel
// on its right (with_legend, output/false_colour.h).
Image render(const scene::Scene& scene, const raytrace::RayScene& rays,
             const RadiosityField& field, const RenderOptions& options);
void write_png(const std::filesystem::path& path, const Image& image);  // atomic
Image read_png(const std::filesystem::path& path);                      // for tests
// `linear` as an OpenEXR file of 32-bit float channels R, G, B (lossless ZIP
// compression), atomically; read_exr fills `linear` (exr.cpp).
void write_exr(const std::filesystem::path& path, const Image& image);
Image read_exr(const std::filesystem::path& path);  // for tests

}  // namespace penumbra::output
