// The shipped Cornell box (scenes/cornell_box.*): what loads, and that every
// face faces the right way.
#include <gtest/gtest.h>

#include <map>

#include "geometry/polygon.h"
#include "scene/scene.h"

namespace penumbra::scene {
namespace {

// A shipped scene of scenes/.
std::string scene_file(const std::string& name) {
  return std::string(PENUMBRA_SOURCE_DIR) + "/scenes/" + name;
}

const std::string& object_of(const Scene& s, const Face& f) {
  return s.object_names[std::size_t(f.object)];
}

TEST(SceneCornellBox, LoadsSeventeenFacesAndOneEmitter) {
  const Scene s = load_scene(scene_file("cornell_box.obj"));
  // floor, ceiling, light, back, right: 1 each; red left wall: 2 triangles
  // (not coplanar, so not merged); each block: top + 4 sides.
  EXPECT_EQ(s.faces.size(), 17u);
  EXPECT_EQ(s.object_names.size(), 8u);
  int emitters = 0;
  for (std::size_t i = 0; i < s.faces.size(); ++i)
    if (s.material_of(int(i)).emits()) {
      ++emitters;
      EXPECT_EQ(object_of(s, s.faces[i]), "light");
      EXPECT_EQ(s.faces[i].normal, Vec3(0, -1, 0));
      EXPECT_EQ(s.faces[i].vertices[0].y, 0.5478);  // 1 mm below the ceiling
    }
  EXPECT_EQ(emitters, 1);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
  EXPECT_FALSE(s.camera.has_value());
}

TEST(SceneCornellBox, NormalsPointIntoTheBoxAndOutOfTheBlocks) {
  const Scene s = load_scene(scene_file("cornell_box.obj"));
  // Box centre from the data set's extents (metres).
  const Vec3 box_centre(0.278, 0.2744, 0.2796);
  // Block centres: the mean of each block's vertices.
  std::map<int, Vec3> block_sum;
  std::map<int, int> block_count;
  for (const Face& f : s.faces)
    for (const Vec3& p : f.vertices) {
      block_sum[f.object] += p;
      ++block_count[f.object];
    }
  int checked = 0;
  for (const Face& f : s.faces) {
    const std::string& name = object_of(s, f);
    const Vec3 c = polygon_centroid(f.vertices);
    const bool block = name == "short_block" || name == "tall_block";
    const Vec3 inside = block ? block_sum[f.object] / double(block_count[f.object]) : box_centre;
    // Outward from a block's centre, inward towards the box's: the cosine
    // with the direction to (from) the centre is clearly positive, not a
    // near-zero rounding artefact.
    const Vec3 expected = block ? c - inside : inside - c;
    EXPECT_GT(dot(f.normal, normalize(expected)), 0.1) << name << " face " << f.source;
    ++checked;
  }
  EXPECT_EQ(checked, 17);
}

TEST(SceneCornellBox, JsonAddsTheDataSetsCamera) {
  const Scene s = load_scene(scene_file("cornell_box.json"));
  EXPECT_EQ(s.faces.size(), 17u);
  ASSERT_TRUE(s.camera.has_value());
  EXPECT_EQ(s.camera->eye, Vec3(0.278, 0.273, -0.8));
  EXPECT_EQ(s.camera->look_at, Vec3(0.278, 0.273, 0));
  EXPECT_EQ(s.camera->up, Vec3(0, 1, 0));
  EXPECT_EQ(s.camera->fov_degrees, 39.3);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
  // Faces of the included OBJ name the OBJ's lines.
  EXPECT_NE(s.faces[0].source.find("cornell_box.obj:"), std::string::npos);
}

TEST(SceneCornellBox, MaterialsAreTheCommonRgbFits) {
  const Scene s = load_scene(scene_file("cornell_box.obj"));
  ASSERT_EQ(s.materials.size(), 4u);
  for (const Material& m : s.materials) {
    // Exact: the MTL numbers are read correctly rounded (tinyobjloader alone
    // reads "0.75" as 0.7500000000000001).
    if (m.name == "white") {
      EXPECT_EQ(m.reflectance, Rgb::all(0.75));
    } else if (m.name == "red") {
      EXPECT_EQ(m.reflectance, Rgb(0.63, 0.065, 0.05));
    } else if (m.name == "green") {
      EXPECT_EQ(m.reflectance, Rgb(0.14, 0.45, 0.091));
    } else {
      EXPECT_EQ(m.name, "light");
      EXPECT_EQ(m.reflectance, Rgb::all(0.78));
      // Warm white: more red than green than blue.
      EXPECT_GT(m.exitance[0], m.exitance[1]);
      EXPECT_GT(m.exitance[1], m.exitance[2]);
    }
  }
}

}  // namespace
}  // namespace penumbra::scene
