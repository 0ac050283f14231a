// The office-interior generator (scene/generate.h): scenes that load without
// an error or a warning at the asked size, the same bytes for the same seed,
// furniture turned and tilted, luminaires under the ceiling and a distant sun.
#include "scene/generate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <tuple>

#include "geometry/polygon.h"
#include "scene/scene.h"
#include "support/cli.h"
#include "util/error.h"

namespace penumbra::scene {
namespace {

namespace fs = std::filesystem;

fs::path generate_file(std::size_t faces, std::uint64_t seed, GeneratedFormat format,
                       const std::string& name) {
  const fs::path dir = test::scratch("penumbra_generate_", name);
  GenerateOptions o;
  o.faces = faces;
  o.seed = seed;
  o.format = format;
  write_generated_interior(dir / "office.json", o);
  return dir / "office.json";
}

bool is_emitter(const Scene& s, int f) { return s.material_of(f).emits(); }

// ----- coincident overlapping faces

// Area of the intersection of two triangles (convex clipping, Sutherland-Hodgman).
double overlap_area(std::vector<Vec2> a, const std::array<Vec2, 3>& b) {
  const double orientation = cross(b[1] - b[0], b[2] - b[0]) > 0 ? 1 : -1;
  for (int k = 0; k < 3 && !a.empty(); ++k) {
    const Vec2 p = b[k], q = b[(k + 1) % 3];
    auto inside = [&](const Vec2& x) { return orientation * cross(q - p, x - p) >= 0; };
    std::vector<Vec2> out;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const Vec2 c = a[i], n = a[(i + 1) % a.size()];
      const bool ci = inside(c), ni = inside(n);
      if (ci) out.push_back(c);
      if (ci != ni) {
        const double t = cross(q - p, c - p) / (cross(q - p, c - p) - cross(q - p, n - p));
        out.push_back(c + (n - c) * t);
      }
    }
    a = out;
  }
  return a.size() < 3 ? 0 : std::abs(signed_area(a));
}

// Area shared by two coplanar faces, in the frame of the first.
double shared_area(const Face& f, const Face& g) {
  double area = 0;
  for (const auto& tf : f.triangles) {
    std::vector<Vec2> a;
    for (int k : tf) a.push_back(f.frame.to_local(f.vertices[std::size_t(k)]));
    for (const auto& tg : g.triangles) {
      std::array<Vec2, 3> b;
      for (int k = 0; k < 3; ++k) b[k] = f.frame.to_local(g.vertices[std::size_t(tg[k])]);
      area += overlap_area(a, b);
    }
  }
  return area;
}

// Pairs of faces in one plane (either orientation) that overlap over more
// than 1e-8 m^2. Faces are bucketed by plane, rounded to 1e-4 (a pair
// straddling a rounding boundary is missed; the test is a net, not a proof).
std::vector<std::pair<int, int>> overlapping_coplanar_faces(const Scene& s) {
  std::map<std::tuple<long, long, long, long>, std::vector<int>> planes;
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    Vec3 n = s.faces[f].normal;
    if (n.x < -1e-9 ||
        (std::abs(n.x) <= 1e-9 && (n.y < -1e-9 || (std::abs(n.y) <= 1e-9 && n.z < 0))))
      n = -n;
    const double d = dot(n, s.faces[f].vertices[0]);
    planes[{std::lround(n.x * 1e4), std::lround(n.y * 1e4), std::lround(n.z * 1e4),
            std::lround(d * 1e4)}]
        .push_back(int(f));
  }
  std::vector<std::pair<int, int>> bad;
  for (const auto& [key, faces] : planes)
    for (std::size_t i = 0; i < faces.size(); ++i) {
      const Face& f = s.faces[std::size_t(faces[i])];
      const Bounds3 bf = polygon_bounds(f.vertices);
      for (std::size_t j = i + 1; j < faces.size(); ++j) {
        const Face& g = s.faces[std::size_t(faces[j])];
        if (!bf.overlaps(polygon_bounds(g.vertices))) continue;
        if (shared_area(f, g) > 1e-8) bad.push_back({faces[i], faces[j]});
      }
    }
  return bad;
}

// ----- tests

TEST(GenerateInterior, LoadsWithoutWarningsAtTheAskedFaceCount) {
  for (std::size_t n : {std::size_t(1000), std::size_t(10000)})
    for (GeneratedFormat format : {GeneratedFormat::kObj, GeneratedFormat::kInline}) {
      SCOPED_TRACE("faces " + std::to_string(n) +
                   (format == GeneratedFormat::kObj ? " obj" : " inline"));
      const fs::path path = generate_file(n, 1, format, "load_" + std::to_string(n));
      const Scene s = load_scene(path.string());
      for (const std::string& w : s.warnings) ADD_FAILURE() << w;
      // The promised band is 15%; the round-robin fill lands at most 4
      // faces below N (its last items are 5-face books; 20 seeds tried).
      EXPECT_GE(double(s.faces.size()), 0.85 * double(n));
      EXPECT_LE(double(s.faces.size()), 1.15 * double(n));
      EXPECT_LE(s.faces.size(), n);
      EXPECT_GE(s.faces.size() + 4, n);
      ASSERT_TRUE(s.camera.has_value());
    }
}

TEST(GenerateInterior, NothingMergesSoTheCountIsTheGeneratorsOwn) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    GenerateOptions o;
    o.faces = 3000;
    o.seed = seed;
    const fs::path dir = test::scratch("penumbra_generate_", "count");
    const GenerateStats st = write_generated_interior(dir / "office.json", o);
    const Scene s = load_scene((dir / "office.json").string());
    EXPECT_EQ(s.faces.size(), st.faces) << "seed " << seed;
    EXPECT_TRUE(s.warnings.empty()) << "seed " << seed;
  }
}

TEST(GenerateInterior, SameSeedSameBytesOtherSeedOtherScene) {
  for (GeneratedFormat format : {GeneratedFormat::kObj, GeneratedFormat::kInline}) {
    GenerateOptions o;
    o.faces = 1000;
    o.seed = 7;
    o.format = format;
    const GeneratedInterior a = generate_interior(o), b = generate_interior(o);
    EXPECT_EQ(a.json, b.json);
    EXPECT_EQ(a.obj, b.obj);
    EXPECT_EQ(a.mtl, b.mtl);
    o.seed = 8;
    const GeneratedInterior c = generate_interior(o);
    if (format == GeneratedFormat::kObj)
      EXPECT_NE(a.obj, c.obj);
    else
      EXPECT_NE(a.json, c.json);
  }
  // The files written are the text generated.
  const fs::path path = generate_file(1000, 7, GeneratedFormat::kObj, "bytes");
  GenerateOptions o;
  o.faces = 1000;
  o.seed = 7;
  const GeneratedInterior a = generate_interior(o, "office");
  EXPECT_EQ(test::slurp(path), a.json);
  EXPECT_EQ(test::slurp(path.parent_path() / "office.obj"), a.obj);
  EXPECT_EQ(test::slurp(path.parent_path() / "office.mtl"), a.mtl);
}

// The net itself: a box bottom lying on a floor is caught, a tile beside the
// floor (sharing an edge) and a box side standing on it are not.
TEST(GenerateInterior, OverlapNetCatchesAFaceLyingOnAnother) {
  const fs::path dir = test::scratch("penumbra_generate_", "net");
  std::ofstream(dir / "net.json") << R"({
    "materials": {"white": {"reflectance": [0.5, 0.5, 0.5]},
                  "lamp": {"reflectance": [0, 0, 0], "exitance": [1, 1, 1]}},
    "polygons": [
      {"vertices": [[0, 0, 0], [0, 0, 1], [1, 0, 1], [1, 0, 0]], "material": "white"},
      {"vertices": [[1, 0, 0], [1, 0, 1], [2, 0, 1], [2, 0, 0]], "material": "white", "object": "tile"},
      {"vertices": [[0.2, 0, 0.2], [0.4, 0, 0.2], [0.4, 0, 0.4], [0.2, 0, 0.4]], "material": "white", "object": "box"},
      {"vertices": [[0.2, 0, 0.2], [0.2, 0.2, 0.2], [0.4, 0.2, 0.2], [0.4, 0, 0.2]], "material": "white", "object": "box"},
      {"vertices": [[0, 2, 0], [1, 2, 0], [1, 2, 1], [0, 2, 1]], "material": "lamp"}
    ]})";
  const Scene s = load_scene((dir / "net.json").string());
  const auto bad = overlapping_coplanar_faces(s);
  ASSERT_EQ(bad.size(), 1u);
  EXPECT_EQ(bad[0], std::make_pair(0, 2));
}

// FNV-1a, 64 bits: a fingerprint of the generated text.
std::uint64_t fingerprint(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

// The promise is the same bytes on every machine, not only twice in one run:
// these fingerprints were taken on x86-64 Linux (GCC 12). If this fails
// after a change to the generator, the change altered the output: update the
// numbers. If it fails on another machine or compiler with no such change,
// the output depends on the platform (a libm call, FMA contraction, an
// unordered container's order): that is the bug.
TEST(GenerateInterior, SameBytesOnEveryMachine) {
  GenerateOptions o;
  o.faces = 1000;
  o.seed = 1;
  const GeneratedInterior a = generate_interior(o, "office");
  EXPECT_EQ(fingerprint(a.json), 15705582522201074336ULL) << "json";
  EXPECT_EQ(fingerprint(a.obj), 18165991685415682610ULL) << "obj";
  EXPECT_EQ(fingerprint(a.mtl), 9290959132888655061ULL) << "mtl";
  o.faces = 10000;
  o.seed = 3;
  o.format = GeneratedFormat::kInline;
  EXPECT_EQ(fingerprint(generate_interior(o).json), 9317814430257296567ULL) << "inline json";
}

TEST(GenerateInterior, NoCoincidentOverlappingFaces) {
  for (std::size_t n : {std::size_t(1000), std::size_t(10000)}) {
    const Scene s = load_scene(generate_file(n, 1, GeneratedFormat::kObj, "overlap").string());
    for (const auto& [f, g] : overlapping_coplanar_faces(s))
      ADD_FAILURE() << "faces " << f << " (" << s.faces[std::size_t(f)].source << ") and " << g
                    << " (" << s.faces[std::size_t(g)].source << ") overlap in one plane";
  }
}

TEST(GenerateInterior, FurnitureIsTurnedAndSomeIsTilted) {
  const Scene s = load_scene(generate_file(1000, 1, GeneratedFormat::kObj, "turned").string());
  std::size_t turned = 0, tilted = 0;
  for (const Face& f : s.faces) {
    const Vec3& n = f.normal;
    const double horizontal = std::hypot(n.x, n.z);
    // 1e-6: far above the rounding of normals of axis-aligned faces, far
    // below the smallest turn or tilt the generator makes (a few degrees).
    if (std::abs(n.y) < 1e-6 && std::abs(n.x) > 1e-6 && std::abs(n.z) > 1e-6) ++turned;
    if (std::abs(n.y) > 1e-6 && horizontal > 1e-6) ++tilted;
  }
  EXPECT_GT(turned, s.faces.size() / 10) << "vertical faces not along x or z";
  EXPECT_GT(tilted, 10u) << "faces neither vertical nor horizontal";
}

TEST(GenerateInterior, LuminairesUnderTheCeilingAndADistantSun) {
  const Scene s = load_scene(generate_file(1000, 1, GeneratedFormat::kObj, "lights").string());
  Bounds3 building;
  for (std::size_t f = 0; f < s.faces.size(); ++f)
    if (!is_emitter(s, int(f)) || s.faces[f].vertices[0].y < 10)
      building.extend(polygon_bounds(s.faces[f].vertices));
  const double ceiling = building.hi.y;
  const Vec3 centre = (building.lo + building.hi) * 0.5;
  int luminaires = 0, suns = 0;
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    if (!is_emitter(s, int(f))) continue;
    const Face& face = s.faces[f];
    const Vec3 c = polygon_centroid(face.vertices);
    if (c.y < ceiling && c.y > ceiling - 0.3) {
      EXPECT_LT(face.normal.y, -0.999999) << "a luminaire faces down";
      ++luminaires;
      continue;
    }
    // The sun: far away, facing the building, small: its light arrives within
    // a fraction of a degree of parallel at every point of a room.
    ++suns;
    const Vec3 to_building = centre - c;
    const double distance = length(to_building);
    EXPECT_GT(distance, 100.0);
    EXPECT_GT(dot(face.normal, to_building / distance), 0.999999);
    EXPECT_LT(std::sqrt(face.area) / distance, 0.01);
    // Its irradiance at normal incidence, E = M A / (pi d^2) for a small
    // Lambertian square facing the receiver: the documented 340 W/m^2 red to
    // 0.1% (the square's finite size).
    const double e = s.material_of(int(f)).exitance[0] * face.area / (kPi * distance * distance);
    EXPECT_NEAR(e, 340, 0.34);
    EXPECT_GT(c.y, ceiling) << "the sun is above the horizon";
  }
  EXPECT_GE(luminaires, 4);
  EXPECT_EQ(suns, 1);
  ASSERT_TRUE(s.camera.has_value());
  const Vec3 eye = s.camera->eye;
  EXPECT_TRUE(eye.x > building.lo.x && eye.x < building.hi.x && eye.z > building.lo.z &&
              eye.z < building.hi.z && eye.y > 0 && eye.y < ceiling)
      << "the camera is inside the building";
}

TEST(GenerateInterior, RejectsAFaceCountOutsideItsRange) {
  GenerateOptions o;
  o.faces = kMinGeneratedFaces - 1;
  EXPECT_THROW(generate_interior(o), InputError);
  o.faces = kMaxGeneratedFaces + 1;
  EXPECT_THROW(generate_interior(o), InputError);
}

// The generated scene goes through the whole pipeline: a direct-only solve on
// a uniform mesh at the default max-edge (about 29,000 elements: the thin
// faces of books and legs at a 20 degree minimum angle) and its image. With
// the exact direct light (back-projection, the default) that takes about 90 s
// on two cores, so the smoke test samples it (4 base rays per emitter
// triangle): about 3 s.
TEST(GenerateInterior, DirectOnlySolveRuns) {
  if (!fs::exists(PENUMBRA_BINARY)) GTEST_SKIP() << "penumbra binary not built";
  const fs::path path = generate_file(1000, 1, GeneratedFormat::kObj, "solve");
  const fs::path out = path.parent_path() / "out";
  const auto start = std::chrono::steady_clock::now();
  const test::RunResult r =
      test::run_cli(PENUMBRA_BINARY,
                    "solve " + path.string() + " -o " + out.string() +
                        " --direct-only --mesh uniform --basis constant --direct sampled --direct-samples 4",
                    path.parent_path());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(out / "image.png"));
  RecordProperty("seconds", std::to_string(seconds));
}

}  // namespace
}  // namespace penumbra::scene
