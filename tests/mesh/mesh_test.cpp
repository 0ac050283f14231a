// Mesh bookkeeping (mesh/mesh.h): an element's area and the check of its
// orientation are taken in its face's frame, where the mesher made it.
#include <gtest/gtest.h>

#include <string>

#include "mesh/mesh.h"

namespace penumbra::mesh {
namespace {

// A sliver between three nearly collinear points of an arrangement: in the
// face's frame its area is positive (1e-17 here; the generated 3,000-face
// office at --significance 0.01 had one of 4e-25, its points 2e-10 apart),
// but its world coordinates, rounded, put the three on one line. The mesh
// is valid; its area is the frame's. Before, finish_mesh refused it as "no
// area" and the run aborted.
TEST(FinishMesh, ASliverWhoseWorldPointsRoundToALineKeepsItsAreaInTheFacesFrame) {
  Mesh m;
  m.vertices = {{{0, 0, 0}, {0, 0}, 0}, {{1, 0, 0}, {1, 0}, 0}, {{0.5, 0, 0}, {0.5, 1e-17}, 0}};
  Element e;
  e.face = 0;
  e.v = {0, 1, 2};
  e.edge_degree = {kBoundary, kBoundary, kBoundary};
  m.elements = {e};
  EXPECT_EQ(mesh_defect(m, 1), std::string());
  finish_mesh(m, 1);
  EXPECT_DOUBLE_EQ(m.elements[0].area, 0.5e-17);
  // Clockwise in the frame is still refused, whatever the world says.
  m.vertices[2].local = {0.5, -1e-17};
  EXPECT_NE(mesh_defect(m, 1).find("clockwise"), std::string::npos);
}

}  // namespace
}  // namespace penumbra::mesh
