#include <gtest/gtest.h>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include "mesh/mesh.h"
namespace penumbra::mesh {
TEST(Scratch, FromFile) {
  const char* path = std::getenv("SCRATCH_FILE");
  if (!path) GTEST_SKIP();
  std::ifstream in(path);
  scene::Scene s;
  s.materials.push_back({"grey", Rgb::all(0.5), Rgb::all(0)});
  std::vector<discontinuity::CriticalSegment> segs;
  for (std::string line; std::getline(in, line);) {
    for (char& c : line) if (c == '(' || c == ')' || c == ',' || c == ':') c = ' ';
    std::istringstream w(line);
    std::string a, b, c; w >> a >> b >> c;
    if (c == "face") {
      int f; w >> f; scene::Face face; double x, y, z;
      while (w >> x >> y >> z) face.vertices.push_back({x, y, z});
      face.material = 0; face.object = f; scene::finish_face(face); s.faces.push_back(face);
    } else if (c == "seg") {
      std::string fw; int f; discontinuity::CriticalSegment sg; std::string dw; 
      w >> fw >> f >> sg.a.x >> sg.a.y >> sg.b.x >> sg.b.y >> dw >> sg.degree;
      sg.face = f; segs.push_back(sg);
    }
  }
  const char* h = std::getenv("SCRATCH_H");
  DiscontinuityMeshStats st;
  const Mesh m = discontinuity_mesh(s, segs, h ? std::atof(h) : 0.75, &st);
  std::printf("%zu elements, snapped %zu rounds %d unsnapped %zu fallback %zu\n", m.elements.size(), st.snapped_points, st.snap_rounds, st.unsnapped_faces, st.faces_without_constraint_splitting);
}
}
