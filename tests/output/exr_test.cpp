// image.exr read back with OpenEXR itself: 32-bit float R, G, B channels
// holding, bit for bit, the linear values the renderer computed per pixel
// (before exposure), and at a pixel that sees the middle of an element the
// radiosity there, checked against the closed form of a point light's
// direct light on a lone wall.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "output/field.h"
#include "output/image.h"
#include "raytrace/ray_scene.h"
#include "pipeline/pipeline.h"
#include "support/scenes.h"
#include "support/cli.h"

namespace fs = std::filesystem;

namespace penumbra::output {
namespace {

fs::path scratch(const std::string& name) { return test::scratch("penumbra_exr_", name); }

// A 2 m wall in the plane z = 0 facing +z, lit by a point light in front
// of it: nothing else in the scene, so the wall's radiosity is its direct
// light alone, B = rho I cos(theta) / r^2.
constexpr double kRho = 0.6;
const Vec3 kLight{0.3, 0.2, 1.0};
const Rgb kIntensity{4, 3, 2};

scene::Scene lit_wall() {
  scene::Scene s;
  s.path = "lit_wall";
  int white = test::add_material(s, "white", Rgb::all(kRho));
  test::add_rect_z(s, -1, 1, -1, 1, 0, true, white);
  s.point_lights.push_back({kLight, kIntensity, "test light"});
  return s;
}

scene::Camera front_camera() {
  scene::Camera c;
  c.eye = {0, 0, 3};
  c.look_at = {0, 0, 0};
  c.up = {0, 1, 0};
  c.fov_degrees = 60;
  return c;
}

// The interleaved R, G, B floats of an EXR file, read with OpenEXR.
std::vector<float> read_rgb_floats(const fs::path& path, int& width, int& height) {
  Imf::InputFile file(path.string().c_str());
  const Imath::Box2i w = file.header().dataWindow();
  EXPECT_EQ(w.min.x, 0);
  EXPECT_EQ(w.min.y, 0);
  width = w.max.x + 1;
  height = w.max.y + 1;
  for (const char* c : {"R", "G", "B"}) {
    const Imf::Channel* channel = file.header().channels().findChannel(c);
    EXPECT_NE(channel, nullptr) << c;
    if (channel) {
      EXPECT_EQ(channel->type, Imf::FLOAT) << c;
    }
  }
  std::vector<float> px(3 * std::size_t(width) * std::size_t(height));
  Imf::FrameBuffer fb;
  const std::size_t xs = 3 * sizeof(float), ys = xs * std::size_t(width);
  char* base = reinterpret_cast<char*>(px.data());
  fb.insert("R", Imf::Slice(Imf::FLOAT, base, xs, ys));
  fb.insert("G", Imf::Slice(Imf::FLOAT, base + 4, xs, ys));
  fb.insert("B", Imf::Slice(Imf::FLOAT, base + 8, xs, ys));
  file.setFrameBuffer(fb);
  file.readPixels(w.min.y, w.max.y);
  return px;
}

std::uint32_t bits(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, 4);
  return b;
}

// Distance from p to the nearest edge of element e (in its plane).
double inradius_at(const mesh::Mesh& m, int e, const Vec3& p) {
  double d = INFINITY;
  for (int k = 0; k < 3; ++k) {
    const Vec3 a = m.vertices[m.elements[e].v[k]].position;
    const Vec3 ab = m.vertices[m.elements[e].v[(k + 1) % 3]].position - a;
    const double t = std::clamp(dot(p - a, ab) / length_squared(ab), 0.0, 1.0);
    d = std::min(d, length(p - (a + ab * t)));
  }
  return d;
}

struct Rendered {
  scene::Scene scene;
  pipeline::Solution solution;
  Image image;
};

Rendered render_wall(basis::Kind kind, int width, int height, int samples_per_side) {
  Rendered r{lit_wall(), {}, {}};
  pipeline::RunOptions o;
  o.basis = kind;
  o.max_edge = 0.5;
  r.solution = pipeline::run(r.scene, o);
  raytrace::RayScene rays(r.scene);
  RadiosityField field(r.scene, r.solution);
  RenderOptions ro;
  ro.width = width;
  ro.height = height;
  ro.samples_per_side = samples_per_side;
  ro.camera = front_camera();
  ro.overlay_mesh = true;  // overlays change the PNG only, never the linear values
  r.image = render(r.scene, rays, field, ro);
  return r;
}

TEST(Exr, HoldsTheRenderersLinearValuesBitForBit) {
  for (auto kind : {basis::Kind::kConstant, basis::Kind::kLinear}) {
    SCOPED_TRACE(basis::kind_name(kind));
    Rendered r = render_wall(kind, 96, 64, 2);
    const fs::path dir = scratch("bits");
    write_exr(dir / "image.exr", r.image);
    int width = 0, height = 0;
    std::vector<float> px = read_rgb_floats(dir / "image.exr", width, height);
    ASSERT_EQ(width, 96);
    ASSERT_EQ(height, 64);
    ASSERT_EQ(px.size(), r.image.linear.size());
    std::size_t lit = 0;
    for (std::size_t i = 0; i < px.size(); ++i) {
      ASSERT_EQ(bits(px[i]), bits(r.image.linear[i])) << "float " << i;
      lit += px[i] > 0;
    }
    // The wall covers 2 / 3.46 of the view's height and 2 / 5.2 of its width
    // (22% of the pixels); the corners see nothing (0).
    EXPECT_GT(lit, px.size() * 15 / 100);
    EXPECT_LT(lit, px.size() * 30 / 100);
    EXPECT_EQ(px[0], 0.0f);
    // read_exr gives the same floats.
    Image back = read_exr(dir / "image.exr");
    EXPECT_EQ(back.linear, r.image.linear);
  }
}

// The pinhole camera of output::render, written out here: a direction
// w + u (2 px - 1) tan(fov/2) aspect + v (1 - 2 py) tan(fov/2) through the
// image point (px, py) in [0, 1]^2 from the top left.
std::array<double, 2> image_point(const scene::Camera& c, double aspect, const Vec3& p) {
  const Vec3 w = normalize(c.look_at - c.eye), u = normalize(cross(w, c.up)), v = cross(u, w);
  const double t = std::tan(0.5 * c.fov_degrees * kPi / 180);
  const Vec3 d = p - c.eye;
  const double a = dot(d, u) / dot(d, w), b = dot(d, v) / dot(d, w);
  return {0.5 * (a / (t * aspect) + 1), 0.5 * (1 - b / t)};
}

TEST(Exr, PixelOnAnElementsMiddleHoldsItsRadiosity) {
  const int width = 128, height = 128;
  // One sample per pixel: the pixel's value is b(x) at one point, with no
  // mean to round.
  Rendered r = render_wall(basis::Kind::kConstant, width, height, 1);
  const fs::path dir = scratch("middle");
  write_exr(dir / "image.exr", r.image);
  int w = 0, h = 0;
  std::vector<float> px = read_rgb_floats(dir / "image.exr", w, h);
  const auto& m = r.solution.mesh;
  const scene::Camera cam = front_camera();
  // A pixel spans 2 tan(30 deg) 3 m / 128 = 2.7 cm of the wall; an element
  // whose centroid is 3 pixel widths from its edges has the pixel's every
  // sample inside it.
  const double footprint = 2 * std::tan(kPi / 6) * 3 / height;
  int checked = 0;
  for (std::size_t e = 0; e < m.elements.size(); ++e) {
    const Vec3 c = m.elements[e].centroid;
    if (inradius_at(m, int(e), c) < 3 * footprint) continue;
    const auto q = image_point(cam, double(width) / height, c);
    const int x = int(q[0] * width), y = int(q[1] * height);
    ASSERT_TRUE(x >= 0 && x < width && y >= 0 && y < height);
    // Constant elements collocate at the centroid, where the exact direct
    // light is the closed form (the wall sees nothing else: no
    // interreflection).
    const Vec3 to_light = kLight - c;
    const double r2 = length_squared(to_light);
    const double cos_theta = to_light.z / std::sqrt(r2);
    for (int ch = 0; ch < 3; ++ch) {
      const float value = px[3 * (std::size_t(y) * width + x) + std::size_t(ch)];
      // The renderer's own value: the solution's, exactly.
      EXPECT_EQ(bits(value), bits(float(r.solution.radiosity[e][ch]))) << "element " << e;
      // The closed form, in doubles to about 1e-15 (the back-projection's
      // rounding), then stored as a float: within 2^-23 relative.
      const double expected = kRho * kIntensity[ch] * cos_theta / r2;
      EXPECT_NEAR(value, expected, expected * 0x1p-23) << "element " << e;
    }
    ++checked;
  }
  EXPECT_GE(checked, 4);
}

}  // namespace
}  // namespace penumbra::output
