// The JSON scene format: what it reads, and the warnings for unknown keys.
#include <gtest/gtest.h>

#include <algorithm>

#include "scene/scene.h"

namespace penumbra::scene {
namespace {

// A file of tests/data/scenes/ (found from the source tree, as CMake defines it).
std::string data_file(const std::string& name) {
  return std::string(PENUMBRA_SOURCE_DIR) + "/tests/data/scenes/" + name;
}

bool has_warning(const Scene& s, const std::string& text) {
  return std::any_of(s.warnings.begin(), s.warnings.end(),
                     [&](const std::string& w) { return w.find(text) != std::string::npos; });
}

TEST(SceneJson, ReadsMaterialsPolygonsLightsAndCamera) {
  const Scene s = load_scene(data_file("scene.json"));
  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(s.materials[0].name, "white");
  EXPECT_EQ(s.materials[0].exitance, Rgb());  // exitance defaults to 0
  EXPECT_EQ(s.materials[1].exitance, Rgb(5, 4, 3));
  ASSERT_EQ(s.point_lights.size(), 1u);
  EXPECT_EQ(s.point_lights[0].intensity, Rgb(1, 1, 1));
  EXPECT_EQ(s.point_lights[0].source, data_file("scene.json") + ": point_lights[0]");
  ASSERT_TRUE(s.camera.has_value());
  EXPECT_EQ(s.camera->fov_degrees, 45);
  EXPECT_EQ(s.object_names[std::size_t(s.faces[0].object)], "floor");
  EXPECT_EQ(s.object_names[std::size_t(s.faces[1].object)], "default");
}

TEST(SceneJson, UnknownKeysWarnWithTheirPath) {
  const Scene s = load_scene(data_file("scene.json"));
  const std::string file = data_file("scene.json");
  EXPECT_TRUE(has_warning(s, file + ": comment: unknown key 'comment'"));
  EXPECT_TRUE(has_warning(s, file + ": camera.aperture: unknown key"));
  EXPECT_TRUE(has_warning(s, file + ": polygons[1].colour: unknown key"));
  EXPECT_TRUE(has_warning(s, file + ": materials.lamp.specular: unknown key"));
  EXPECT_EQ(s.warnings.size(), 4u);
}

TEST(SceneJson, IncludedObjComesFirstAndItsMaterialsCanBeRedefined) {
  const Scene s = load_scene(data_file("include_obj.json"));
  ASSERT_EQ(s.faces.size(), 2u);
  EXPECT_NE(s.faces[0].source.find("quad.obj:"), std::string::npos);
  EXPECT_EQ(s.faces[1].source, data_file("include_obj.json") + ": polygons[0]");
  const Material& light = s.material_of(0);
  EXPECT_EQ(light.name, "light");
  EXPECT_EQ(light.exitance, Rgb(1, 2, 3));  // the JSON's definition wins
  // The MTL's "red" is used by nothing.
  EXPECT_TRUE(has_warning(s, "material 'red' is not used"));
}

}  // namespace
}  // namespace penumbra::scene
