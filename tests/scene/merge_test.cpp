// Merging coplanar adjacent faces of one object, and the canonical form that
// makes a polygon and any split of it into triangles load to the same Face,
// bit for bit.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>

#include "scene/loaders.h"
#include "scene/scene.h"

namespace penumbra::scene {
namespace {

// A file of tests/data/scenes/ (found from the source tree, as CMake defines it).
std::string data_file(const std::string& name) {
  return std::string(PENUMBRA_SOURCE_DIR) + "/tests/data/scenes/" + name;
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z);
}

// Everything downstream stages read from a Face, compared bit for bit (the
// source line differs by construction and is not compared).
void expect_identical(const Face& a, const Face& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i)
    EXPECT_TRUE(same_bits(a.vertices[i], b.vertices[i]))
        << "vertex " << i << ": " << a.vertices[i] << " vs " << b.vertices[i];
  EXPECT_TRUE(same_bits(a.normal, b.normal)) << a.normal << " vs " << b.normal;
  EXPECT_TRUE(same_bits(a.area, b.area)) << a.area << " vs " << b.area;
  EXPECT_EQ(a.material, b.material);
  EXPECT_EQ(a.object, b.object);
  EXPECT_TRUE(same_bits(a.frame.origin, b.frame.origin));
  EXPECT_TRUE(same_bits(a.frame.u, b.frame.u));
  EXPECT_TRUE(same_bits(a.frame.v, b.frame.v));
  EXPECT_TRUE(same_bits(a.frame.n, b.frame.n));
  ASSERT_EQ(a.local.size(), b.local.size());
  for (std::size_t i = 0; i < a.local.size(); ++i)
    EXPECT_TRUE(same_bits(a.local[i].x, b.local[i].x) && same_bits(a.local[i].y, b.local[i].y));
  EXPECT_EQ(a.triangles, b.triangles);
}

TEST(SceneMerge, QuadAndBothTriangleSplitsGiveIdenticalFaces) {
  const Scene quad = load_scene(data_file("quad.obj"));
  ASSERT_EQ(quad.faces.size(), 1u);
  // Canonical start: the lexicographically smallest vertex, (0, 0, 0.1),
  // although the file lists the quad from its second vertex.
  EXPECT_EQ(quad.faces[0].vertices[0], Vec3(0, 0, 0.1));
  for (const char* split : {"quad_split_ac.obj", "quad_split_bd.obj"}) {
    SCOPED_TRACE(split);
    const Scene s = load_scene(data_file(split));
    ASSERT_EQ(s.faces.size(), 1u);
    expect_identical(quad.faces[0], s.faces[0]);
    // The merged face keeps its first member's source line.
    EXPECT_EQ(s.faces[0].source,
              data_file(split) + (std::string(split) == "quad_split_ac.obj" ? ":9" : ":10"));
  }
}

TEST(SceneMerge, ObjAndJsonOfOneQuadGiveIdenticalFaces) {
  // Regression: tinyobjloader's own number parser is not correctly rounded
  // ("0.75" read as 0.7500000000000001), so OBJ coordinates used to differ
  // from the JSON's (nlohmann, correctly rounded) in the last bit. The OBJ
  // loader now takes strtod's value of each `v` number.
  const Scene obj = load_scene(data_file("quad.obj"));
  const Scene json = load_scene(data_file("quad.json"));
  ASSERT_EQ(obj.faces.size(), 1u);
  ASSERT_EQ(json.faces.size(), 1u);
  expect_identical(obj.faces[0], json.faces[0]);
  EXPECT_EQ(obj.materials[0].reflectance, json.materials[0].reflectance);
}

TEST(SceneMerge, LShapeFromFourTrianglesIsOneHexagon) {
  const Scene s = load_scene(data_file("l_shape.obj"));
  ASSERT_EQ(s.faces.size(), 1u);
  const Face& f = s.faces[0];
  const std::vector<Vec3> expected = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0},
                                      {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
  EXPECT_EQ(f.vertices, expected);
  EXPECT_EQ(f.area, 3.0);  // exact: small integers
  EXPECT_EQ(f.normal, Vec3(0, 0, 1));
  EXPECT_EQ(f.triangles.size(), 4u);
}

TEST(SceneMerge, CollinearBoundaryVertexIsRemoved) {
  const Scene s = load_scene(data_file("l_shape_collinear.obj"));
  ASSERT_EQ(s.faces.size(), 1u);
  const std::vector<Vec3> expected = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0},
                                      {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
  EXPECT_EQ(s.faces[0].vertices, expected);
  // Same face as the 4-triangle version, bit for bit.
  expect_identical(s.faces[0], load_scene(data_file("l_shape.obj")).faces[0]);
}

TEST(SceneMerge, DifferentMaterialsDoNotMerge) {
  const Scene s = load_scene(data_file("different_materials.obj"));
  ASSERT_EQ(s.faces.size(), 2u);
  EXPECT_NE(s.faces[0].material, s.faces[1].material);
  EXPECT_EQ(s.faces[0].vertices.size(), 3u);
  EXPECT_EQ(s.faces[1].vertices.size(), 3u);
}

TEST(SceneMerge, DifferentObjectsDoNotMerge) {
  const Scene s = load_scene(data_file("different_objects.obj"));
  ASSERT_EQ(s.faces.size(), 2u);
  EXPECT_NE(s.faces[0].object, s.faces[1].object);
  EXPECT_EQ(s.object_names[std::size_t(s.faces[0].object)], "first");
  EXPECT_EQ(s.object_names[std::size_t(s.faces[1].object)], "second");
}

TEST(SceneMerge, NonCoplanarAdjacentFacesDoNotMerge) {
  const Scene s = load_scene(data_file("fold.obj"));
  ASSERT_EQ(s.faces.size(), 2u);
  EXPECT_EQ(s.faces[0].vertices.size(), 3u);
  EXPECT_EQ(s.faces[1].vertices.size(), 3u);
}

TEST(SceneMerge, RingAroundAHoleStaysSeparate) {
  // Boundary of the union is two loops: not one simple polygon.
  const Scene s = load_scene(data_file("ring.obj"));
  ASSERT_EQ(s.faces.size(), 4u);
  for (const Face& f : s.faces) EXPECT_EQ(f.vertices.size(), 4u);
  // Unmerged faces keep their file order.
  EXPECT_EQ(s.faces[0].source, data_file("ring.obj") + ":14");
  EXPECT_EQ(s.faces[3].source, data_file("ring.obj") + ":17");
}

TEST(SceneMerge, MergedFaceTakesItsFirstMembersPlace) {
  // scene.json: a floor quad, then two lamp triangles that merge into one.
  const Scene s = load_scene(data_file("scene.json"));
  ASSERT_EQ(s.faces.size(), 2u);
  EXPECT_EQ(s.faces[0].vertices.size(), 4u);
  EXPECT_EQ(s.faces[1].vertices.size(), 4u);
  EXPECT_EQ(s.faces[1].source, data_file("scene.json") + ": polygons[1]");
  EXPECT_EQ(s.faces[1].normal, Vec3(0, 0, -1));
}

TEST(SceneCanonicalPolygon, StartsAtLexicographicallySmallestVertex) {
  const std::vector<Vec3> square = {{1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 0}};
  const std::vector<Vec3> expected = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  EXPECT_EQ(canonical_polygon(square), expected);
  // Ties in x are broken by y, then z.
  const std::vector<Vec3> tri = {{0, 1, 0}, {1, 0, 0}, {0, 0, 1}};
  EXPECT_EQ(canonical_polygon(tri)[0], Vec3(0, 0, 1));
}

TEST(SceneCanonicalPolygon, RemovesOnlyVerticesInsideAStraightEdge) {
  // (0.5, 0, 0) is on the edge; (2, 0, 0) beyond its neighbours would be a
  // spike, not a collinear vertex, and a triangle never loses a vertex.
  const std::vector<Vec3> with_midpoint = {{0, 0, 0}, {0.5, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_EQ(canonical_polygon(with_midpoint).size(), 3u);
  const std::vector<Vec3> triangle = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_EQ(canonical_polygon(triangle), triangle);
}

}  // namespace
}  // namespace penumbra::scene
