// The 8-bit sRGB encoding (output::to_srgb8) against IEC 61966-2-1's
// transfer function, and a picture at a fixed exposure whose pixels are
// the encoding of a closed-form radiosity times that exposure.
//
// A plain gamma of 2.2 is within 2 codes of sRGB above linear 0.05, and a
// picture 12% too dark still looks like a picture: only values checked
// against the standard see either.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "output/field.h"
#include "output/image.h"
#include "raytrace/ray_scene.h"
#include "pipeline/pipeline.h"
#include "support/scenes.h"

namespace penumbra::output {
namespace {

// IEC 61966-2-1 (1999), section 5.2 (encoding) and 5.3 (decoding), written
// out here: linear L in [0, 1] to the non-linear value V in [0, 1].
double iec_encode(double l) {
  return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1 / 2.4) - 0.055;
}
double iec_decode(double v) {
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

TEST(Srgb, EncodesTheStandardsReferenceValues) {
  // Values of the standard's curve, rounded to 8 bits (V * 255 to the
  // nearest integer): the ends, the linear segment (0.001 -> 0.01292), its
  // boundary (0.0031308 -> 0.04045, code 10.3), 18% grey (-> 0.4614, code
  // 117.6), 0.214 (-> 0.49996, the middle code 127.5 rounded down) and half
  // (-> 0.7354, code 187.5). A gamma of 2.2 gives 11, 19, 31, 117 and 186
  // at 0.001, 0.0031308, 0.01, 0.18 and 0.5.
  EXPECT_EQ(to_srgb8(0.0), 0);
  EXPECT_EQ(to_srgb8(0.001), 3);
  EXPECT_EQ(to_srgb8(0.0031308), 10);
  EXPECT_EQ(to_srgb8(0.01), 25);
  EXPECT_EQ(to_srgb8(0.18), 118);
  EXPECT_EQ(to_srgb8(0.214), 127);
  EXPECT_EQ(to_srgb8(0.5), 188);
  EXPECT_EQ(to_srgb8(1.0), 255);
  // Display values are clamped to [0, 1] first.
  EXPECT_EQ(to_srgb8(-0.5), 0);
  EXPECT_EQ(to_srgb8(7.0), 255);
}

TEST(Srgb, EveryCodeIsTheDecodedCodeEncodedAgain) {
  // Each code's linear value by the standard's decoding, encoded again: the
  // same code (V * 255 lands within 1e-9 of the integer, far from the 0.5
  // where rounding turns). And halfway between two codes' linear values the
  // encoding picks one of the two.
  for (int c = 0; c <= 255; ++c) {
    EXPECT_EQ(int(to_srgb8(iec_decode(c / 255.0))), c) << "code " << c;
    if (c < 255) {
      const double mid = 0.5 * (iec_decode(c / 255.0) + iec_decode((c + 1) / 255.0));
      const int got = to_srgb8(mid);
      EXPECT_TRUE(got == c || got == c + 1) << "between codes " << c << " and " << c + 1;
      EXPECT_EQ(got, int(std::lround(255 * iec_encode(mid)))) << "between " << c << ", " << c + 1;
    }
  }
}

// A 2 m wall in z = 0 facing +z, alone, lit by a point light: its radiosity
// is its direct light, B = rho I cos(theta) / r^2 (as in exr_test.cpp).
constexpr double kRho = 0.6;
const Vec3 kLight{0.3, 0.2, 1.0};
const Rgb kIntensity{4, 3, 2};

TEST(Png, PixelsAreTheEncodedClosedFormRadiosityTimesTheExposure) {
  scene::Scene s;
  s.path = "lit_wall";
  const int white = test::add_material(s, "white", Rgb::all(kRho));
  test::add_rect_z(s, -1, 1, -1, 1, 0, true, white);
  s.point_lights.push_back({kLight, kIntensity, "test light"});
  pipeline::RunOptions o;
  o.basis = basis::Kind::kConstant;
  o.max_edge = 0.5;
  const pipeline::Solution sol = pipeline::run(s, o);
  raytrace::RayScene rays(s);
  RadiosityField field(s, sol);
  scene::Camera cam;
  cam.eye = {0, 0, 3};
  cam.look_at = {0, 0, 0};
  cam.up = {0, 1, 0};
  cam.fov_degrees = 60;
  const int size = 128;
  // A pixel spans 2 tan(30 deg) 3 m / 128 = 2.7 cm of the wall; its one
  // sample lies in the element whose centroid it is nearest when that
  // centroid is 3 pixel widths from the element's edges (constant elements:
  // the value of the whole element).
  const double footprint = 2 * std::tan(kPi / 6) * 3 / size;
  const mesh::Mesh& m = sol.mesh;
  // Exposures putting the wall's values in the middle of the range and in
  // the darks (where sRGB's linear segment and gamma 2.2 differ most).
  for (double exposure : {0.2, 0.006}) {
    SCOPED_TRACE(exposure);
    RenderOptions ro;
    ro.width = ro.height = size;
    ro.samples_per_side = 1;
    ro.camera = cam;
    ro.exposure = exposure;
    const Image img = render(s, rays, field, ro);
    int checked = 0;
    for (std::size_t e = 0; e < m.elements.size(); ++e) {
      const Vec3 c = m.elements[e].centroid;
      double inradius = INFINITY;
      for (int k = 0; k < 3; ++k) {
        const Vec3 a = m.vertices[m.elements[e].v[k]].position;
        const Vec3 ab = m.vertices[m.elements[e].v[(k + 1) % 3]].position - a;
        const double t = std::clamp(dot(c - a, ab) / length_squared(ab), 0.0, 1.0);
        inradius = std::min(inradius, length(c - (a + ab * t)));
      }
      if (inradius < 3 * footprint) continue;
      // The camera looks straight down -z at the wall 3 m away, up +y:
      // the centroid's image point, from the top left.
      const double t = std::tan(kPi / 6);
      const int x = int(0.5 * (c.x / (3 * t) + 1) * size);
      const int y = int(0.5 * (1 - c.y / (3 * t)) * size);
      ASSERT_TRUE(x >= 0 && x < size && y >= 0 && y < size);
      const Vec3 to_light = kLight - c;
      const double r2 = length_squared(to_light);
      const double cos_theta = to_light.z / std::sqrt(r2);
      for (int ch = 0; ch < 3; ++ch) {
        const double b = kRho * kIntensity[ch] * cos_theta / r2;
        const int expected = int(std::lround(255 * iec_encode(std::min(1.0, b * exposure))));
        const int got = img.rgb[3 * (std::size_t(y) * size + x) + std::size_t(ch)];
        // Within one code: the float radiosity of the solution and the
        // rounding of V * 255 may land on either side of a half code.
        EXPECT_NEAR(got, expected, 1) << "element " << e << " channel " << ch << " B " << b;
      }
      ++checked;
    }
    EXPECT_GE(checked, 4);
  }
}

// The automatic exposure is a percentile of the surface, not of the mesh's
// elements: a wall of 99 m^2 at B = 1 W/m^2 with a hundred 1 cm^2 elements
// at 10 W/m^2 in a corner is a picture of the wall (0.85 / 1); counted by
// elements, the 97th percentile would be the corner's 10 and the wall a
// tenth as bright. The lamp's own elements (brighter still) are left out.
TEST(Srgb, AutomaticExposureIsAPercentileByArea) {
  scene::Scene scene;
  test::add_material(scene, "white", Rgb::all(0.5));
  test::add_material(scene, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(scene, 0, 10, 0, 10, 0, true, 0, 0);
  test::add_rect_z(scene, 0, 1, 0, 1, 3, false, 1, 1);
  pipeline::Solution s;
  s.options.basis = basis::Kind::kConstant;
  auto element = [&](int face, double area, double b) {
    mesh::Element e;
    e.face = face;
    e.area = area;
    s.mesh.elements.push_back(e);
    s.radiosity.push_back(Rgb::all(b));
  };
  element(0, 99.0, 1.0);
  for (int k = 0; k < 100; ++k) element(0, 1e-4, 10.0);
  for (int k = 0; k < 50; ++k) element(1, 0.02, 1000.0);
  EXPECT_DOUBLE_EQ(auto_exposure(scene, s), 0.85);
  // And the other way round: when the bright part is 4% of the area it sets
  // the exposure (the 97th percentile lies in it).
  s.mesh.elements[0].area = 96;
  for (int k = 1; k <= 100; ++k) s.mesh.elements[std::size_t(k)].area = 0.04;
  EXPECT_DOUBLE_EQ(auto_exposure(scene, s), 0.085);
}

}  // namespace
}  // namespace penumbra::output
