// The geometry that follows the OBJ loader on one input (as obj_input.cpp:
// an OBJ, then optionally `%%` and its MTL): what parses is meshed by the
// uniform mesher and, with its critical curves (contact curves too, EEE
// off), by the discontinuity mesher without the light's layers, at the
// default element size. Either may refuse with InputError; otherwise each
// mesh must cover every face exactly: its elements' areas sum to the
// face's. Scenes of more than kMaxFaces faces are skipped, so that one
// input stays a small job. The meshers run on one thread: TBB's splitting
// of their loops (instrumented header code) would otherwise cover edges by
// counts that vary from run to run, and so would the corpus a run keeps,
// which tests/parsers/short_runs.sh needs to be the same every time.
#include <tbb/global_control.h>

#include "discontinuity/critical.h"
#include "mesh/mesh.h"
#include "parsers/parser_input.h"

namespace {

constexpr std::size_t kMaxFaces = 64;

void check_covers(const penumbra::scene::Scene& s, const penumbra::mesh::Mesh& m) {
  std::vector<double> area(s.faces.size(), 0);
  for (const auto& e : m.elements) {
    PENUMBRA_CHECK(e.face >= 0 && std::size_t(e.face) < s.faces.size());
    PENUMBRA_CHECK(e.area > 0);
    area[std::size_t(e.face)] += e.area;
  }
  // Rounding of the elements' areas in doubles, relative to the face's.
  for (std::size_t f = 0; f < s.faces.size(); ++f)
    PENUMBRA_CHECK(std::abs(area[f] - s.faces[f].area) <= 1e-6 * s.faces[f].area);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace penumbra;
  static const tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  static const parsers::InputFolder folder;
  const std::string path = folder.write(data, size, {"scene.obj", "scene.mtl"}).string();
  return parsers::expect_value_or_input_error(
      [&] {
        scene::Scene s = scene::load_scene(path);
        if (s.faces.size() > kMaxFaces) return s;
        const double max_edge = mesh::default_max_edge(s);
        check_covers(s, mesh::uniform_mesh(s, max_edge));
        discontinuity::CriticalOptions o;
        o.eee = false;
        check_covers(s, mesh::discontinuity_mesh(s, discontinuity::critical_segments(s, o), max_edge));
        return s;
      },
      parsers::check_scene);
}
