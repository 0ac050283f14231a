// Output files: PLY structure, probe face lookup and error rows, the exact
// reference at the points, atomic writes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "geometry/lambert.h"
#include "discontinuity/critical.h"
#include "output/image.h"
#include "output/lines.h"
#include "output/ply.h"
#include "output/probe.h"
#include "output/solution_io.h"
#include "pipeline/pipeline.h"
#include "support/scenes.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_path.h"
#include "support/cli.h"

namespace fs = std::filesystem;

namespace penumbra::output {
namespace {

using test::lit_floor;

fs::path scratch(const std::string& name) { return test::scratch("penumbra_output_", name); }

TEST(Ply, HeaderCountsMatchBody) {
  scene::Scene s = lit_floor();
  pipeline::RunOptions o;
  o.mesh = "uniform";
  o.max_edge = 0.25;
  for (auto kind : {basis::Kind::kConstant, basis::Kind::kGouraud}) {
    o.basis = kind;
    pipeline::Solution sol = pipeline::run(s, o);
    fs::path dir = scratch("ply");
    write_ply(dir / "r.ply", s, sol, 1.0);
    std::ifstream in(dir / "r.ply");
    std::string line;
    std::size_t vertices = 0, faces = 0;
    while (std::getline(in, line) && line != "end_header") {
      std::istringstream ls(line);
      std::string a, b;
      ls >> a >> b;
      if (a == "element" && b == "vertex") ls >> vertices;
      if (a == "element" && b == "face") ls >> faces;
    }
    ASSERT_EQ(line, "end_header");
    EXPECT_EQ(faces, sol.mesh.elements.size());
    std::size_t body = 0;
    while (std::getline(in, line)) ++body;
    EXPECT_EQ(body, vertices + faces);
    // Constant elements are flat: three vertices of their own each.
    if (kind == basis::Kind::kConstant) EXPECT_EQ(vertices, 3 * faces);
    else EXPECT_EQ(vertices, sol.mesh.vertices.size());
    for (const auto& e : fs::directory_iterator(dir))  // no temporary left behind
      EXPECT_EQ(e.path().extension(), ".ply") << e.path();
  }
}

// lines.json names the face that casts each VE, EV and plane segment. For
// EV segments that is checked by the geometry: the segment lies in the
// wedge's plane, through the emitter vertex and the named face's edge
// (1e-9 of the plane's unit normal times lengths of order 1: rounding).
TEST(LinesJson, EachWedgeSegmentNamesTheFaceThatCastsIt) {
  scene::Scene s;
  const int grey = test::add_material(s, "grey", Rgb::all(0.5));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, -1, 1, -1, 1, 0, true, grey, 0);
  const int light = test::add_rect_z(s, -0.1, 0.1, -0.1, 0.1, 1, false, lamp, 1);
  test::add_box(s, {-0.2, -0.1, 0.3}, {0.1, 0.2, 0.5}, false, grey, 2);
  const auto segments = discontinuity::critical_segments(s, discontinuity::CriticalOptions{});
  const nlohmann::json j = nlohmann::json::parse(output::lines_json(s, segments));
  ASSERT_EQ(j["segments"].size(), segments.size());
  int ev = 0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const auto& c = segments[i];
    const auto& js = j["segments"][i];
    const bool wedge = c.kind == discontinuity::CurveKind::kEV || c.kind == discontinuity::CurveKind::kVE ||
                       c.kind == discontinuity::CurveKind::kPlane;
    ASSERT_EQ(js.contains("occluder"), wedge) << i;
    if (!wedge) continue;
    EXPECT_EQ(js["occluder"].get<int>(), c.occluder);
    if (c.kind != discontinuity::CurveKind::kEV) continue;
    ++ev;
    const scene::Face& o = s.faces[std::size_t(c.occluder)];
    const Vec3 v = s.faces[std::size_t(light)].vertices[std::size_t(c.vertex)];
    const Vec3 e0 = o.vertices[std::size_t(c.edge)], e1 = o.vertices[(std::size_t(c.edge) + 1) % o.vertices.size()];
    const Vec3 n = normalize(cross(e0 - v, e1 - v));
    for (const char* end : {"a", "b"}) {
      const Vec3 p{js[end][0].get<double>(), js[end][1].get<double>(), js[end][2].get<double>()};
      EXPECT_NEAR(dot(p - v, n), 0, 1e-9) << "segment " << i << " end " << end;
    }
  }
  EXPECT_GT(ev, 4);
}

TEST(Probe, FindsFacesAndRejectsPointsOnNone) {
  scene::Scene s = lit_floor();
  EXPECT_EQ(find_face(s, {0.5, 0.5, 0}, {0, 0, 1}), 1);
  EXPECT_EQ(find_face(s, {0.5, 0.5, 1e-7}, {0, 0, 1}), 1);   // within 1e-6 of the plane
  EXPECT_EQ(find_face(s, {0.5, 0.5, 1e-5}, {0, 0, 1}), -1);  // off the plane
  EXPECT_EQ(find_face(s, {0.5, 0.5, 0}, {0, 0, -1}), -1);    // wrong side
  EXPECT_EQ(find_face(s, {1.5, 0.5, 0}, {0, 0, 1}), -1);     // outside the polygon
  EXPECT_EQ(find_face(s, {0.3, 0.0, 0.5}, {0, 0, 1}), 2);    // the blocker's top
}

TEST(Reference, EqualsLambertWhereUnoccludedAndZeroInUmbra) {
  scene::Scene s = lit_floor();
  std::vector<ProbePoint> pts(2);
  pts[0].position = {-0.5, -0.5, 0};  // sees the whole light
  pts[0].normal = {0, 0, 1};
  pts[1].position = {0.3, 0.0, 0.0};  // under the blocker
  pts[1].normal = {0, 0, 1};
  auto rows = reference(s, pts);
  double f = point_polygon_form_factor(pts[0].position, {0, 0, 1}, s.faces[0].vertices);
  // Back-projection with nothing in the way is Lambert's formula itself.
  EXPECT_NEAR(rows[0].irradiance[0], 12 * f, 1e-12);
  EXPECT_NEAR(rows[0].radiosity[1], 0.6 * 10 * f, 1e-12);
  EXPECT_EQ(rows[0].face, 1);
  // Below the blocker's centre the blocker (0.2 x 0.2 at half height) hides
  // part of the light, not all of it.
  double free = 12 * point_polygon_form_factor(pts[1].position, {0, 0, 1}, s.faces[0].vertices);
  EXPECT_LT(rows[1].irradiance[0], 0.9 * free);
  EXPECT_GT(rows[1].irradiance[0], 0.0);
}

TEST(Probe, CsvHasHeaderAndErrorRow) {
  scene::Scene s = lit_floor();
  pipeline::RunOptions o;
  o.mesh = "uniform";
  o.basis = basis::Kind::kConstant;
  o.max_edge = 0.25;
  o.transport.direct_only = true;
  pipeline::Solution sol = pipeline::run(s, o);
  std::vector<ProbePoint> pts(2);
  pts[0].position = {-0.5, -0.5, 0};
  pts[0].normal = {0, 0, 1};
  pts[1].position = {5, 5, 5};
  pts[1].normal = {0, 0, 1};
  auto rows = probe(s, sol, pts);
  std::string csv = probe_csv(rows);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "x,y,z,face,B_r,B_g,B_b,H_r,H_g,H_b");
  EXPECT_NE(csv.find("\n5,5,5,-1,nan,nan,nan,nan,nan,nan\n"), std::string::npos) << csv;
  // Direct only with exact direct light: H at a probe point is exact.
  double f = point_polygon_form_factor(pts[0].position, {0, 0, 1}, s.faces[0].vertices);
  EXPECT_NEAR(rows[0].irradiance[0], 12 * f, 1e-12);
}

TEST(Probe, ReadsPointsAndNamesBadLines) {
  fs::path dir = scratch("points");
  {
    std::ofstream(dir / "ok.csv") << "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n\n1,2,3,0,1,0\n";
    std::ofstream(dir / "bad.csv") << "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n0,zero,0,0,0,1\n";
    std::ofstream(dir / "short.csv") << "x,y,z,nx,ny,nz\n0,0,0,0,0\n";
    std::ofstream(dir / "header.csv") << "x,y,z\n0,0,0\n";
    // Normals whose squared length under- or overflows a double.
    std::ofstream(dir / "scaled.csv") << "x,y,z,nx,ny,nz\n0,0,0,0,1e-200,0\n0,0,0,0,1e200,0\n"
                                         "0,0,0,3e-300,4e-300,0\n0,0,0,0,0,0\n";
  }
  EXPECT_EQ(read_probe_points(dir / "ok.csv").size(), 2u);
  {
    std::ofstream(dir / "scaled_ok.csv") << "x,y,z,nx,ny,nz\n0,0,0,0,1e-200,0\n0,0,0,0,1e200,0\n"
                                            "0,0,0,3e-300,4e-300,0\n";
    const auto pts = read_probe_points(dir / "scaled_ok.csv");
    ASSERT_EQ(pts.size(), 3u);
    EXPECT_EQ(pts[0].normal.y, 1.0);
    EXPECT_EQ(pts[1].normal.y, 1.0);
    EXPECT_NEAR(pts[2].normal.x, 0.6, 1e-15);
    EXPECT_NEAR(pts[2].normal.y, 0.8, 1e-15);
  }
  auto message = [&](const char* f) {
    try {
      read_probe_points(dir / f);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("bad.csv").find("bad.csv:3: 'zero' is not a number"), std::string::npos);
  EXPECT_NE(message("short.csv").find("short.csv:2: expected 6"), std::string::npos);
  EXPECT_NE(message("header.csv").find("header.csv:1: expected the header"), std::string::npos);
  EXPECT_NE(message("scaled.csv").find("scaled.csv:5: zero-length normal"), std::string::npos);
}

// A damaged solution.json is bad input: each damage below aborted on an
// internal check, allocated without bound or threw a bare library error.
TEST(SolutionFile, DamagedFilesAreMalformedInputNotAborts) {
  scene::Scene s = lit_floor();
  pipeline::RunOptions o;
  o.mesh = "uniform";
  o.max_edge = 0.3;
  o.basis = basis::Kind::kLinear;
  const pipeline::Solution a = pipeline::run(s, o);
  const fs::path dir = scratch("damaged_solution");
  write_solution(dir / "good.json", a);
  nlohmann::json good;
  std::ifstream(dir / "good.json") >> good;
  const std::vector<std::pair<std::string, std::function<void(nlohmann::json&)>>> damages = {
      {"mesh element 0: vertex index 1000000 out of range",
       [](nlohmann::json& j) { j["mesh"]["elements"][0][1] = 1000000; }},
      {"mesh element 0: face 99 out of range", [](nlohmann::json& j) { j["mesh"]["elements"][0][0] = 99; }},
      {"no area, or clockwise",
       [](nlohmann::json& j) { j["mesh"]["elements"][0][2] = j["mesh"]["elements"][0][1]; }},
      {"edge degree 300 not in -2..2", [](nlohmann::json& j) { j["mesh"]["elements"][0][4] = 300; }},
      {"mesh vertex 0: face 7 out of range", [](nlohmann::json& j) { j["mesh"]["vertices"][0][5] = 7; }},
      {"mesh.faces -1 does not fit", [](nlohmann::json& j) { j["mesh"]["faces"] = -1; }},
      {"mesh.faces 1000000000 does not fit", [](nlohmann::json& j) { j["mesh"]["faces"] = 1000000000; }},
      {"critical segment on face 99",
       [](nlohmann::json& j) { j["critical"] = {{99, 0, 0, 1, 1, 1, 0, "EV", 0, 0, 0}}; }},
      {"not a Penumbra solution file", [](nlohmann::json& j) { j = nlohmann::json::array({1, 2}); }},
      {"scene_hash is not 16 hexadecimal digits", [](nlohmann::json& j) { j["scene_hash"] = "12x4"; }},
      // Found by the solution parser target (docs/testing.md, "Parser
      // targets"), with the element below: a format that is not a string
      // threw nlohmann's type_error (exit 1); a missing option was read past
      // the end of the object (AddressSanitizer). Found by reading: an
      // integer field holding 1e300 was cast to int (undefined behaviour).
      {"not a Penumbra solution file", [](nlohmann::json& j) { j["format"] = nlohmann::json::array(); }},
      {"key 'solver' not found", [](nlohmann::json& j) { j["options"].erase("solver"); }},
      {"array index 6 is out of range", [](nlohmann::json& j) { j["mesh"]["elements"][0].erase(1); }},
      {"mesh.faces is 1e+300 (rule: an integer", [](nlohmann::json& j) { j["mesh"]["faces"] = 1e300; }},
      {"mesh.vertices[0][5] is 0.5 (rule: an integer",
       [](nlohmann::json& j) { j["mesh"]["vertices"][0][5] = 0.5; }},
      {"options.seed is -1 (rule: an integer from 0", [](nlohmann::json& j) { j["options"]["seed"] = -1; }},
      // An element repeated: its edges are in three elements, which the DOF
      // numbering refused with a std::logic_error (exit 1).
      {"in more than two elements",
       [](nlohmann::json& j) { j["mesh"]["elements"].push_back(j["mesh"]["elements"][0]); }},
      // Was "--basis: unknown basis", naming an option the user never gave.
      {"options.basis 'cubic' is not constant", [](nlohmann::json& j) { j["options"]["basis"] = "cubic"; }},
      {"scene_hash is not 16 hexadecimal digits",
       [](nlohmann::json& j) { j["scene_hash"] = "0123456789abcdeg"; }},
      // Were read as the default method without a word.
      {"options.direct is \"exakt\" (rule: exact or sampled)",
       [](nlohmann::json& j) { j["options"]["direct"] = "exakt"; }},
      {"options.solver is 3 (rule: sor or progressive)", [](nlohmann::json& j) { j["options"]["solver"] = 3; }},
      {"options.transport is \"sparse\" (rule: dense or hierarchical)",
       [](nlohmann::json& j) { j["options"]["transport"] = "sparse"; }},
      {"options.mesh is \"adaptive\" (rule: uniform or discontinuity)",
       [](nlohmann::json& j) { j["options"]["mesh"] = "adaptive"; }},
  };
  for (const auto& [expected, damage] : damages) {
    nlohmann::json j = good;
    damage(j);
    const fs::path path = dir / "solution.json";
    std::ofstream(path) << j.dump();
    std::string message = "no error";
    try {
      read_solution(path);
    } catch (const InputError& e) {
      message = e.what();
    }
    EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
    EXPECT_NE(message.find(expected), std::string::npos) << message;
  }
}

// A Linux path is bytes: a Latin-1 "sc\xe8ne.json" is not UTF-8, which JSON
// text must be (nlohmann refused to write it: exit 1, an empty folder). The
// solution keeps the bytes (as hex) and shows the path with U+FFFD.
TEST(SolutionFile, ScenePathThatIsNotUtf8RoundTrips) {
  EXPECT_TRUE(is_utf8("sc\xc3\xa8ne.json"));
  EXPECT_FALSE(is_utf8("sc\xe8ne.json"));
  EXPECT_FALSE(is_utf8("\xc0\xaf"));          // overlong '/'
  EXPECT_FALSE(is_utf8("\xed\xa0\x80"));      // a surrogate
  EXPECT_FALSE(is_utf8("a\xe2\x82"));          // cut short
  EXPECT_EQ(utf8_for_display("sc\xe8ne"), "sc\xef\xbf\xbdne");
  EXPECT_EQ(utf8_for_display("sc\xc3\xa8ne"), "sc\xc3\xa8ne");
  scene::Scene s = lit_floor();
  pipeline::RunOptions o;
  o.mesh = "uniform";
  o.basis = basis::Kind::kConstant;
  o.max_edge = 0.3;
  pipeline::Solution a = pipeline::run(s, o);
  const fs::path dir = scratch("latin1_path");
  a.scene_path = (dir / "sc\xe8ne.json").string();
  write_solution(dir / "solution.json", a);
  EXPECT_EQ(read_solution(dir / "solution.json").scene_path, a.scene_path);
  write_stats(dir / "stats.json", s, a);
  nlohmann::json stats;
  std::ifstream(dir / "stats.json") >> stats;
  EXPECT_NE(stats["scene"].get<std::string>().find("sc\xef\xbf\xbdne.json"), std::string::npos);
}

TEST(SolutionFile, RoundTrips) {
  scene::Scene s = lit_floor();
  pipeline::RunOptions o;
  o.mesh = "uniform";
  o.max_edge = 0.3;
  o.basis = basis::Kind::kGouraud;
  pipeline::Solution a = pipeline::run(s, o);
  fs::path dir = scratch("solution");
  write_solution(dir / "solution.json", a);
  pipeline::Solution b = read_solution(dir / "solution.json");
  EXPECT_EQ(b.mesh.elements.size(), a.mesh.elements.size());
  EXPECT_EQ(b.options.basis, basis::Kind::kGouraud);
  for (std::size_t i = 0; i < a.radiosity.size(); ++i) EXPECT_EQ(a.radiosity[i], b.radiosity[i]);
  ASSERT_EQ(a.nodal_radiosity.size(), b.nodal_radiosity.size());
  for (std::size_t v = 0; v < a.nodal_radiosity.size(); ++v)
    EXPECT_EQ(a.nodal_radiosity[v], b.nodal_radiosity[v]);
}

}  // namespace
}  // namespace penumbra::output
