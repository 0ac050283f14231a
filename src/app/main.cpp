// The penumbra command line (docs/usage.md): thin; parses, calls
// the library, reports. Bad input exits 2 with the message; nothing is written.
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "output/error.h"
#include "output/gltf.h"
#include "output/grid.h"
#include "output/image.h"
#include "output/lines.h"
#include "output/path_reference.h"
#include "output/probe.h"
#include "output/solution_io.h"
#include "output/viewer.h"
#include "output/solve_folder.h"
#include "scene/generate.h"
#include "scene/scene.h"
#include "solve/arguments.h"
#include "solve/pipeline.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/output_folder.h"

namespace fs = std::filesystem;
using namespace penumbra;

namespace {

scene::Scene with_warnings(scene::Scene s) {
  for (const auto& w : s.warnings) std::fprintf(stderr, "penumbra: warning: %s\n", w.c_str());
  return s;
}

scene::Scene load(const std::string& path) { return with_warnings(scene::load_scene(path)); }

struct CameraArgs {
  std::vector<double> eye, look_at, up;
  double fov = 0;
  void add(CLI::App* cmd) {
    cmd->add_option("--eye", eye, "camera position x y z")->expected(3);
    cmd->add_option("--look-at", look_at, "point the camera looks at")->expected(3);
    cmd->add_option("--up", up, "camera up direction")->expected(3);
    cmd->add_option("--fov", fov, "vertical field of view, degrees")->check(CLI::Range(1.0, 179.0));
  }
  std::optional<scene::Camera> camera(const scene::Scene& s) const {
    if (eye.empty() && look_at.empty() && up.empty() && fov == 0) return std::nullopt;
    scene::Camera c = output::default_camera(s);
    if (!eye.empty()) c.eye = {eye[0], eye[1], eye[2]};
    if (!look_at.empty()) c.look_at = {look_at[0], look_at[1], look_at[2]};
    if (!up.empty()) c.up = {up[0], up[1], up[2]};
    if (fov > 0) c.fov_degrees = fov;
    scene::check_coordinates(c.eye, "--eye", "camera eye");
    scene::check_coordinates(c.look_at, "--look-at", "camera look-at point");
    scene::check_coordinates(c.up, "--up", "camera up direction");
    if (length(c.look_at - c.eye) == 0) throw InputError("--eye/--look-at", "camera has no direction");
    if (length(cross(c.look_at - c.eye, c.up)) == 0)
      throw InputError("--up", "up direction is parallel to the view direction");
    return c;
  }
};

bool is_exr(const fs::path& path) {
  std::string e = path.extension().string();
  for (char& c : e) c = char(std::tolower((unsigned char)c));
  return e == ".exr";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Penumbra: radiosity with discontinuity meshing"};
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);

  // solve
  auto* solve_cmd = app.add_subcommand("solve", "mesh, solve and write OUT/");
  std::string scene_path, out_dir;
  // The defaults are SolveArguments' (solve/arguments.h), which the Python
  // module shares.
  solve::SolveArguments sa;
  bool no_image = false;
  solve_cmd->add_option("scene", scene_path, "scene file (.obj, .json, .gltf or .glb)")->required();
  solve_cmd->add_option("-o,--out", out_dir, "output folder")->required();
  bool no_contact = false;
  bool no_layers = false;
  solve_cmd->add_option("--mesh", sa.mesh, "discontinuity (default) or uniform")->check(CLI::IsMember({"uniform", "discontinuity"}));
  solve_cmd->add_option("--significance", sa.significance, "drop (emitter, occluder) pairs whose largest effect is below this fraction (docs/significance.md)")->check(CLI::Range(solve::kMinSignificance, solve::kMaxSignificance));
  solve_cmd->add_flag("--no-contact", no_contact, "no contact curves where faces touch or cross (docs/contact-curves.md)");
  solve_cmd->add_flag("--no-layers", no_layers, "no layers across penumbra strips (docs/architecture.md, the discontinuity mesh)");
  solve_cmd->add_option("--basis", sa.basis, "quadratic (default), linear, constant or gouraud")->check(CLI::IsMember({"constant", "gouraud", "linear", "quadratic"}));
  solve_cmd->add_option("--max-edge", sa.max_edge, "largest element edge, metres (default: scene diagonal / 16)")->check(CLI::PositiveNumber);
  solve_cmd->add_flag("--direct-only", sa.direct_only, "first bounce only: B = E + rho H_direct");
  solve_cmd->add_option("--direct", sa.direct, "direct light: sampled|exact")->check(CLI::IsMember({"sampled", "exact"}));
  solve_cmd->add_option("--direct-samples", sa.direct_samples, "shadow rays per emitter triangle (sampled direct)")->check(CLI::PositiveNumber);
  solve_cmd->add_option("--visibility-samples", sa.visibility_samples, "shadow rays per element pair (0: adaptive)")->check(CLI::NonNegativeNumber);
  solve_cmd->add_option("--transport", sa.transport, "interreflection: hierarchical (default) or dense (the n x n matrix)")->check(CLI::IsMember({"hierarchical", "dense"}));
  solve_cmd->add_option("--link-tolerance", sa.link_tolerance, "hierarchical: largest node radius / distance for a link (smaller: more accurate, ~1/t^2 more links)")->check(CLI::Range(solve::kMinLinkTolerance, solve::kMaxLinkTolerance));
  solve_cmd->add_option("--memory-limit", sa.memory_limit_gb, "refuse a transport estimated above this many GB (default: 3/4 of physical memory)")->check(CLI::PositiveNumber);
  solve_cmd->add_option("--solver", sa.solver, "sor|progressive")->check(CLI::IsMember({"sor", "progressive"}));
  solve_cmd->add_option("--relaxation", sa.relaxation, "SOR relaxation factor")->check(CLI::Range(solve::kMinRelaxation, solve::kMaxRelaxation));
  solve_cmd->add_option("--tolerance", sa.tolerance, "relative residual to stop at")->check(CLI::PositiveNumber);
  solve_cmd->add_option("--seed", sa.seed, "random seed for visibility sampling");
  solve_cmd->add_flag("--no-image", no_image, "do not render OUT/image.png and OUT/image.exr");
  solve_cmd->add_option("--threads", threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);

  // probe / reference
  std::string points_path, csv_out;
  auto* probe_cmd = app.add_subcommand("probe", "radiosity and irradiance of a solution at points");
  probe_cmd->add_option("out", out_dir, "solved output folder")->required();
  probe_cmd->add_option("points", points_path, "CSV with header x,y,z,nx,ny,nz")->required();
  probe_cmd->add_option("-o,--output", csv_out, "write the CSV here (default: stdout)");
  probe_cmd->add_option("--threads", threads, "worker threads (0: all cores)");
  bool photometric = false;
  probe_cmd->add_flag("--photometric", photometric,
                      "add the columns illuminance_lux (of H) and luminance_cd_m2 (of B), docs/usage.md");
  auto* ref_cmd = app.add_subcommand(
      "reference", "exact direct light at points (back-projection); --total: path-traced total light");
  ref_cmd->add_option("scene", scene_path, "scene file")->required();
  ref_cmd->add_option("points", points_path, "CSV with header x,y,z,nx,ny,nz")->required();
  ref_cmd->add_option("-o,--output", csv_out, "write the CSV here (default: stdout)");
  ref_cmd->add_option("--threads", threads, "worker threads (0: all cores)");
  bool ref_total = false;
  output::PathReferenceOptions path_options;
  auto* total_flag = ref_cmd->add_flag(
      "--total", ref_total, "total light: exact direct plus path-traced interreflection, with standard errors");
  ref_cmd->add_option("--paths", path_options.paths, "paths per point (--total; a multiple of 16: 16 stratified batches)")
      ->check(CLI::Range(2, 1 << 30))->needs(total_flag);
  ref_cmd->add_option("--seed", path_options.seed, "random seed of the paths (--total)")->needs(total_flag);
  ref_cmd->add_flag("--photometric", photometric,
                    "add the columns illuminance_lux and luminance_cd_m2 (not with --total)")
      ->excludes(total_flag);

  // render
  std::string image_path, overlay;
  output::RenderOptions ro;
  CameraArgs cam;
  auto* render_cmd = app.add_subcommand("render", "picture of a solution");
  render_cmd->add_option("out", out_dir, "solved output folder")->required();
  render_cmd->add_option("-o,--output", image_path, "image to write: PNG, or OpenEXR (linear W/m^2) if it ends in .exr")->required();
  render_cmd->add_option("--width", ro.width)->check(CLI::Range(1, 16384));
  render_cmd->add_option("--height", ro.height)->check(CLI::Range(1, 16384));
  render_cmd->add_option("--spp-side", ro.samples_per_side, "stratified samples per pixel side")->check(CLI::Range(1, 16));
  render_cmd->add_option("--exposure", ro.exposure, "multiplier on W/m^2 (default: automatic)")->check(CLI::NonNegativeNumber);
  render_cmd->add_option("--overlay", overlay, "comma list: mesh,critical");
  render_cmd->add_option("--threads", threads, "worker threads (0: all cores)");
  std::string false_colour;
  render_cmd->add_option("--false-colour", false_colour,
                         "luminance (cd/m^2) or illuminance (lux), with a legend")
      ->check(CLI::IsMember({"luminance", "illuminance"}));
  render_cmd->add_option("--scale-max", ro.scale_max,
                         "top of the false-colour scale (default: 99th percentile, rounded up)")
      ->check(CLI::PositiveNumber);
  cam.add(render_cmd);

  // grid
  std::string grid_plane, grid_dir;
  output::GridOptions grid_options;
  auto* grid_cmd = app.add_subcommand(
      "grid", "illuminance on a work plane or a face: CSV, false-colour PNG, E_min/E_avg/E_max/U0");
  grid_cmd->add_option("out", out_dir, "solved output folder")->required();
  auto* plane_opt = grid_cmd->add_option(
      "--plane", grid_plane, "work plane AXIS=VALUE facing +AXIS (y=0.75) or -AXIS=VALUE facing -AXIS");
  auto* face_opt = grid_cmd->add_option("--face", grid_options.face,
                                        "a face of the scene (index in the scene's face order)")
                       ->check(CLI::NonNegativeNumber);
  plane_opt->excludes(face_opt);
  grid_cmd->add_option("--spacing", grid_options.spacing, "metres between grid points")->required();
  grid_cmd->add_option("--scale-max", grid_options.scale_max,
                       "top of the picture's scale in lux (default: E_max, rounded up)")
      ->check(CLI::PositiveNumber);
  grid_cmd->add_option("-o,--output", grid_dir, "folder to write grid.csv, grid.png, grid.json (default: OUT)");
  grid_cmd->add_option("--threads", threads, "worker threads (0: all cores)");
  // view
  std::string viewer_path;
  output::ViewerOptions vo;
  CameraArgs view_cam;
  auto* view_cmd = app.add_subcommand("view", "one self-contained HTML page that shows a solution in a browser");
  view_cmd->add_option("out", out_dir, "solved output folder")->required();
  view_cmd->add_option("-o,--output", viewer_path, "HTML file to write")->required();
  view_cmd->add_option("--exposure", vo.exposure, "multiplier on W/m^2 at 0 EV (default: automatic, as image.png)")->check(CLI::PositiveNumber);
  view_cam.add(view_cmd);

  // lines
  auto* lines_cmd = app.add_subcommand("lines", "critical curves: lines.json and one SVG per face");
  lines_cmd->add_option("scene", scene_path, "scene file")->required();
  lines_cmd->add_option("-o,--out", out_dir, "output folder")->required();
  lines_cmd->add_option("--max-edge", sa.max_edge, "element size of the pictured mesh")->check(CLI::PositiveNumber);
  lines_cmd->add_option("--significance", sa.significance, "significance threshold")->check(CLI::Range(solve::kMinSignificance, solve::kMaxSignificance));
  lines_cmd->add_flag("--no-contact", no_contact, "no contact curves");
  lines_cmd->add_flag("--no-layers", no_layers, "no layers across penumbra strips");
  lines_cmd->add_option("--threads", threads, "worker threads (0: all cores)");

  // error
  std::string reference_arg, error_json;
  int error_level = output::kDefaultErrorLevel;
  auto* error_cmd = app.add_subcommand(
      "error", "L2 error of a solution's reflected radiosity B - E against a reference");
  error_cmd->add_option("out", out_dir, "solved output folder")->required();
  error_cmd->add_option("--reference", reference_arg,
                        "exact (back-projection, direct-only solutions) or another solved "
                        "folder of the same scene")->required();
  error_cmd->add_option("--level", error_level, "quadrature: each element split into 4^L sub-triangles")
      ->check(CLI::Range(0, output::kMaxErrorLevel));
  error_cmd->add_option("-o,--output", error_json, "JSON to write (default: OUT/error.json)");
  error_cmd->add_option("--threads", threads, "worker threads (0: all cores)");

  // generate
  std::string generate_out, generate_format = "obj";
  std::size_t generate_faces = 0;
  std::uint64_t generate_seed = 1;
  auto* generate_cmd = app.add_subcommand(
      "generate", "write a furnished office interior of about N faces (docs/scene-format.md)");
  generate_cmd->add_option("out", generate_out, "scene file to write (.json)")->required();
  generate_cmd->add_option("--faces", generate_faces, "face count of the loaded scene, within a few faces")
      ->required()
      ->check(CLI::Range(scene::kMinGeneratedFaces, scene::kMaxGeneratedFaces));
  generate_cmd->add_option("--seed", generate_seed, "random seed (same faces and seed: same bytes)");
  generate_cmd->add_option("--format", generate_format,
                           "obj: polygons in OUT.obj (+ OUT.mtl) beside OUT.json; inline: in OUT.json")
      ->check(CLI::IsMember({"obj", "inline"}));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  std::size_t(threads));

  try {
    if (*solve_cmd) {
      scene::Scene scene = load(scene_path);
      sa.contact = !no_contact;
      sa.layers = !no_layers;
      sa.threads = threads;
      solve::Solution s = solve::run(scene, solve::run_options(sa));
      // Everything is computed before the first file is written.
      fs::path out(out_dir);
      output::write_solve_folder(out, scene, s, !no_image);
      std::fprintf(stderr,
                   "penumbra: %zu faces, %zu elements, %d %s iterations (residual %.2g), "
                   "%.2f s; wrote %s\n",
                   scene.faces.size(), s.mesh.elements.size(), s.iterations,
                   sa.solver.c_str(), s.residual, s.seconds.total, out.string().c_str());
      if (!s.converged) {
        std::fprintf(stderr, "penumbra: warning: the solver did not reach the tolerance\n");
      }
    } else if (*ref_cmd && ref_total) {
      auto start = std::chrono::steady_clock::now();
      scene::Scene scene = load(scene_path);
      auto points = output::read_probe_points(points_path);
      double cap = output::depth_cap_bias_factor(scene);
      if (std::isinf(cap))
        std::fprintf(stderr,
                     "penumbra: warning: reflectance 1: paths end only at the depth cap of %d "
                     "vertices, which may leave out light without bound where such faces "
                     "enclose each other (docs/architecture.md, path-traced reference)\n",
                     output::kMaxPathHits);
      else if (cap > 1e-6)
        std::fprintf(stderr,
                     "penumbra: warning: reflectances near 1: the depth cap of %d vertices may "
                     "leave out up to %.2g times the largest direct irradiance "
                     "(docs/architecture.md, path-traced reference)\n",
                     output::kMaxPathHits, cap);
      auto rows = output::path_reference(scene, points, path_options);
      std::size_t on_faces = 0;
      std::uint64_t hits = 0;
      for (const auto& r : rows) {
        if (r.total.face < 0)
          std::fprintf(stderr, "penumbra: warning: %s:%d: point is on no face\n",
                       points_path.c_str(), r.total.point.line);
        else
          ++on_faces;
        hits += r.hits;
      }
      if (csv_out.empty())
        std::cout << output::path_reference_csv(rows);
      else
        output::write_path_reference_csv(csv_out, rows);
      double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      double total_paths = double(on_faces) * path_options.paths;
      std::fprintf(stderr,
                   "penumbra: total light at %zu points, %d paths each, %.2f vertices per path, "
                   "RMS relative standard error of H %.3g%%, %.2f s\n",
                   on_faces, path_options.paths, total_paths > 0 ? double(hits) / total_paths : 0.0,
                   100 * output::rms_relative_se(rows), seconds);
    } else if (*probe_cmd || *ref_cmd) {
      std::vector<output::ProbeResult> rows;
      if (*probe_cmd) {
        solve::Solution s = output::read_solution(fs::path(out_dir) / "solution.json");
        scene::Scene scene = with_warnings(output::load_solution_scene(s));
        auto points = output::read_probe_points(points_path);
        rows = output::probe(scene, s, points);
      } else {
        scene::Scene scene = load(scene_path);
        auto points = output::read_probe_points(points_path);
        rows = output::reference(scene, points);
      }
      for (const auto& r : rows)
        if (r.face < 0)
          std::fprintf(stderr, "penumbra: warning: %s:%d: point is on no face\n",
                       points_path.c_str(), r.point.line);
      if (csv_out.empty())
        std::cout << output::probe_csv(rows, photometric);
      else
        output::write_probe_csv(csv_out, rows, photometric);
    } else if (*lines_cmd) {
      scene::Scene scene = load(scene_path);
      discontinuity::CriticalOptions co;
      co.significance = sa.significance;
      co.contact = !no_contact;
      discontinuity::CriticalStats cs;
      auto segments = discontinuity::critical_segments(scene, co, &cs);
      mesh::Mesh m = solve::lit_discontinuity_mesh(
          scene, segments, sa.max_edge > 0 ? sa.max_edge : mesh::default_max_edge(scene), nullptr,
          !no_layers);
      {
        OutputFolder folder{fs::path(out_dir), "lines.json"};
        output::write_lines(folder.path(), scene, segments, m);
        folder.commit();
      }
      std::fprintf(stderr, "penumbra: %zu critical segments from %llu wedges; wrote %s\n",
                   segments.size(), (unsigned long long)cs.wedges, out_dir.c_str());
    } else if (*error_cmd) {
      auto start = std::chrono::steady_clock::now();
      fs::path out(out_dir);
      if (!fs::is_directory(out))
        throw InputError(out_dir, "no such folder (expected a solved output folder, see `penumbra solve`)");
      fs::path solution_file = out / "solution.json";
      solve::Solution s = output::read_solution(solution_file);
      scene::Scene scene = with_warnings(output::load_solution_scene(s));
      output::L2Options lo;
      lo.level = error_level;
      output::ErrorReport report;
      report.solution = fs::absolute(out).string();
      report.scene = s.scene_path;
      report.elements = s.mesh.elements.size();
      report.dofs = output::read_stats_dofs(out);
      if (reference_arg == "exact") {
        report.reference = "exact";
        report.l2 = output::error_against_exact(scene, s, lo, solution_file.string());
      } else {
        fs::path ref_dir(reference_arg);
        if (!fs::is_directory(ref_dir))
          throw InputError(reference_arg, "no such folder (--reference is exact or a solved output folder)");
        fs::path ref_file = ref_dir / "solution.json";
        solve::Solution ref = output::read_solution(ref_file);
        report.reference = fs::absolute(ref_dir).string();
        report.reference_elements = ref.mesh.elements.size();
        report.reference_dofs = output::read_stats_dofs(ref_dir);
        bool on_reference_mesh = false;
        report.l2 = output::error_between(scene, s, ref, lo, solution_file.string(),
                                          ref_file.string(), &on_reference_mesh);
        report.quadrature_mesh = on_reference_mesh ? "reference" : "solution";
      }
      report.seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      fs::path json_path = error_json.empty() ? out / "error.json" : fs::path(error_json);
      output::write_error_json(json_path, report);
      const auto& l2 = report.l2;
      std::fprintf(stderr,
                   "penumbra: L2 error of B - E against %s: %.4g%% (r %.4g%%, g %.4g%%, b %.4g%%), "
                   "absolute %.4g W/m^2, over %.4g m^2, level %d, %llu points, %.2f s; wrote %s\n",
                   reference_arg == "exact" ? "exact direct light" : report.reference.c_str(),
                   100 * l2.summary_relative, 100 * l2.relative[0], 100 * l2.relative[1],
                   100 * l2.relative[2], l2.summary_absolute, l2.area, l2.level,
                   (unsigned long long)l2.points, report.seconds, json_path.string().c_str());
    } else if (*render_cmd) {
      solve::Solution s = output::read_solution(fs::path(out_dir) / "solution.json");
      scene::Scene scene = with_warnings(output::load_solution_scene(s));
      std::stringstream ss(overlay);
      std::string item;
      while (std::getline(ss, item, ',')) {
        if (item == "mesh") ro.overlay_mesh = true;
        else if (item == "critical") ro.overlay_critical = true;
        else if (!item.empty()) throw InputError("--overlay", "unknown overlay '" + item + "' (mesh, critical)");
      }
      ro.camera = cam.camera(scene);
      if (false_colour == "luminance") ro.false_colour = output::FalseColour::kLuminance;
      if (false_colour == "illuminance") ro.false_colour = output::FalseColour::kIlluminance;
      if (ro.scale_max > 0 && ro.false_colour == output::FalseColour::kNone)
        throw InputError("--scale-max", "needs --false-colour luminance|illuminance");
      if (is_exr(image_path) && ro.false_colour != output::FalseColour::kNone)
        throw InputError("--false-colour", "an OpenEXR image holds the radiosity in W/m^2; "
                                           "false colour is written as PNG only");
      output::Image image = output::render_solution(scene, s, ro);
      if (is_exr(image_path))
        output::write_exr(image_path, image);
      else
        output::write_png(image_path, image);
    } else if (*grid_cmd) {
      auto start = std::chrono::steady_clock::now();
      if (grid_plane.empty() && grid_options.face < 0)
        throw InputError("grid", "give the work plane (--plane y=0.75) or a face (--face N)");
      if (!(grid_options.spacing > 0))
        throw InputError("--spacing", "must be a positive number of metres (got " +
                                          std::to_string(grid_options.spacing) + ")");
      if (!grid_plane.empty()) {
        output::GridOptions plane = output::parse_plane(grid_plane);
        grid_options.axis = plane.axis;
        grid_options.value = plane.value;
        grid_options.sign = plane.sign;
      }
      fs::path out(out_dir);
      if (!fs::is_directory(out))
        throw InputError(out_dir, "no such folder (expected a solved output folder, see `penumbra solve`)");
      solve::Solution s = output::read_solution(out / "solution.json");
      scene::Scene scene = with_warnings(output::load_solution_scene(s));
      output::IlluminanceGrid grid;
      {
        raytrace::RayScene rays(scene);
        grid = output::layout_grid(scene, rays, grid_options);
      }
      output::measure_grid(scene, s, grid);
      const output::GridSummary summary = output::summarize(grid);
      const output::Image picture = output::grid_image(grid, summary);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const std::string json = output::grid_json(grid, summary, fs::absolute(out).string(),
                                                 s.scene_path, seconds);
      // Everything is computed before the first file is written.
      fs::path dir = grid_dir.empty() ? out : fs::path(grid_dir);
      fs::create_directories(dir);
      write_bytes_atomically(dir / "grid.csv", output::grid_csv(grid));
      output::write_png(dir / "grid.png", picture);
      write_bytes_atomically(dir / "grid.json", json);
      std::cout << output::grid_table(grid, summary);
      std::fprintf(stderr, "penumbra: %zu grid points, %.2f s; wrote %s\n", summary.points, seconds,
                   dir.string().c_str());
    } else if (*view_cmd) {
      solve::Solution s = output::read_solution(fs::path(out_dir) / "solution.json");
      scene::Scene scene = with_warnings(output::load_solution_scene(s));
      vo.camera = view_cam.camera(scene);
      output::write_viewer(viewer_path, scene, s, vo);
      std::fprintf(stderr, "penumbra: %zu elements, %zu critical segments; wrote %s\n",
                   s.mesh.elements.size(), s.critical.size(), viewer_path.c_str());
    } else if (*generate_cmd) {
      auto start = std::chrono::steady_clock::now();
      if (fs::path(generate_out).extension() != ".json")
        throw InputError(generate_out, "the generated scene is a JSON file: name it OUT.json");
      scene::GenerateOptions go;
      go.faces = generate_faces;
      go.seed = generate_seed;
      go.format = generate_format == "inline" ? scene::GeneratedFormat::kInline
                                              : scene::GeneratedFormat::kObj;
      scene::GenerateStats gs = scene::write_generated_interior(generate_out, go);
      std::fprintf(stderr,
                   "penumbra: %zu faces: %d x %d rooms, %zu doors, %zu windows, %zu luminaires, "
                   "%zu desks, %zu chairs, %zu laptops, %zu bookcases, %zu books, %zu boards, "
                   "a sun; %.2f s; wrote %s\n",
                   gs.faces, gs.rooms_x, gs.rooms_z, gs.doors, gs.windows, gs.luminaires, gs.desks,
                   gs.chairs, gs.laptops, gs.bookcases, gs.books, gs.boards,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                   generate_out.c_str());
    }
  } catch (const InputError& e) {
    std::fprintf(stderr, "penumbra: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "penumbra: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
