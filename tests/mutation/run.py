#!/usr/bin/python3
"""Deliberate bugs, each of which some test must catch.

Each mutation names a source file, a snippet of it that occurs exactly once,
its replacement, and the test binary and GoogleTest filter that should fail
once the replacement is in. For each mutation this script puts the
replacement in, rebuilds only that test binary, runs it with the filter
(with a timeout, and a memory limit where the mutation may make CGAL eat
memory), records whether the tests failed (killed) or passed (survived), and
puts the original file back, always, also on Ctrl-C. A crash, an abort or a
timeout counts as killed, and the table says which.

    /usr/bin/python3 tests/mutation/run.py               # all, then a table
    /usr/bin/python3 tests/mutation/run.py --only NAME   # one (repeatable)
    /usr/bin/python3 tests/mutation/run.py --list

Before the mutations, each filter is run on the unchanged build (the
baseline): a filter that fails without the mutation proves nothing, and is
reported as such. After the run the touched binaries are rebuilt from the
original sources, and the working tree is checked to be unchanged
(git diff --quiet). Python 3 standard library only.
"""

import argparse
import dataclasses
import os
import resource
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.join(ROOT, "build", "release")


@dataclasses.dataclass
class Mutation:
    name: str
    file: str         # relative to the repository root
    original: str     # must occur exactly once in the file
    replacement: str
    binary: str       # test target, e.g. test_transport
    gtest_filter: str
    what: str         # one line: the bug
    timeout: int = 300             # seconds for the test run
    memory_limit_mb: int = 0       # address-space limit of the test run; 0: none


MUTATIONS = [
    Mutation(
        "clip-sides-outward",
        "src/transport/exact_direct.cpp",
        "        const Vec3& m = side[std::size_t(ed.clip_sides[c])];",
        "        const Vec3 m = side[std::size_t(ed.clip_sides[c])] * -1.0;",
        "test_transport", "ExactDirect.HalfCoveredManySided*",
        "exact direct light: projections clipped to the outside of the culling cone's sides"),
    Mutation(
        "hider-cache-trusted-untested",
        "src/transport/exact_direct.cpp",
        "    if (h >= 0) {\n      if (project_face(h)) {",
        "    if (h >= 0) {\n      if (project_face(h) || true) {",
        "test_transport", "ExactDirect.CulledAndPlainPaths*",
        "exact direct light: the face that last hid an emitter is taken to hide it from every point"),
    Mutation(
        "hides-region-edges-ignored",
        "src/transport/exact_direct_search.cpp",
        "      if (!(inward[k] == Vec3{}) && !(dot(q - piece[k], inward[k]) > inside)) return false;",
        "      if (q.x > 1e300) return false;",
        "test_transport", "ExactDirect.EmitterHiddenFromAWholeReceiverFaceOnly:ExactDirect.CulledAndPlainPaths*",
        "exact direct light: a piece is taken to hide an emitter from a region wherever its plane lies between them"),
    Mutation(
        "wall-edges-ignored",
        "src/transport/exact_direct_search.cpp",
        "    if (!apart(face.local[i], face.local[(i + 1) % face.local.size()], k, inside)) return false;",
        "    if (!apart(face.local[i], face.local[(i + 1) % face.local.size()], k, inside) && false)\n"
        "      return false;",
        "test_transport", "ExactDirect.WallCull*",
        "lit mesher's light: a wall is taken to hide a light wherever its plane lies between, doors and all"),
    Mutation(
        "visible-fraction-unweighted",
        "src/transport/transport.cpp",
        "    const double w = detail::kernel_weight(x, n, y, tn);\n    if (w == 0) return;",
        "    const double w = detail::kernel_weight(x, n, y, tn) > 0 ? 1.0 : 0.0;\n"
        "    if (w == 0) return;",
        "test_transport", "VisibleFraction.*",
        "constant elements: the visible fraction counts rays without their kernel weight"),
    Mutation(
        "node-moments-unweighted",
        "src/transport/higher_order_transport.cpp",
        "    const double w = detail::kernel_weight(x, n, y, tn);\n    if (w == 0) return;",
        "    const double w = detail::kernel_weight(x, n, y, tn) > 0 ? 1.0 : 0.0;\n"
        "    if (w == 0) return;",
        "test_transport", "VisibleFraction.*",
        "P1 and P2 elements: the occluded moments count rays without their kernel weight"),
    Mutation(
        "sor-without-relaxation",
        "src/solve/solve.cpp",
        "r[i] = r[i] * (1.0 - o.relaxation) + gs * o.relaxation;",
        "r[i] = gs;",
        "test_solve", "Sor.*",
        "dense SOR: the relaxation factor is ignored (always Gauss-Seidel)"),
    Mutation(
        "jacobi-without-relaxation",
        "src/solve/solve.cpp",
        "const Rgb next = r[i] * (1.0 - o.relaxation) + target * o.relaxation;",
        "const Rgb next = target;",
        "test_solve", "Sor.*",
        "hierarchical (Jacobi) sweep: the relaxation factor is ignored"),
    Mutation(
        "strip-layers-halved",
        "src/mesh/thin_parts.cpp",
        "return int(std::min(double(kMaxLayers), std::ceil(wanted)));",
        "return int(std::min(double(kMaxLayers), std::ceil(wanted / 2)));",
        "test_output", "Convergence.LinearDirectErrorOnTheDistantLight*",
        "half the layers across penumbra strips"),
    Mutation(
        "strip-layers-quartered",
        "src/mesh/thin_parts.cpp",
        "return int(std::min(double(kMaxLayers), std::ceil(wanted)));",
        "return int(std::min(double(kMaxLayers), std::ceil(wanted / 4)));",
        "test_output", "Convergence.LinearDirectErrorOnTheDistantLight*",
        "a quarter of the layers across penumbra strips"),
    Mutation(
        "srgb-gamma-2.2",
        "src/output/field.cpp",
        "double s = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055;",
        "double s = std::pow(x, 1 / 2.2);",
        "test_output", "Srgb.*:Png.*",
        "a plain gamma 2.2 instead of the sRGB curve"),
    Mutation(
        "picture-12-percent-darker",
        "src/output/image.cpp",
        "colour[i] = sum * (exposure / (k * k));",
        "colour[i] = sum * (0.88 * exposure / (k * k));",
        "test_output", "Png.*",
        "the picture 12% darker than its exposure says"),
    Mutation(
        "display-12-percent-darker",
        "src/output/field.cpp",
        "double display_linear(double exposed) { return std::clamp(exposed, 0.0, 1.0); }",
        "double display_linear(double exposed) { return std::clamp(0.88 * exposed, 0.0, 1.0); }",
        "test_output", "Srgb.*",
        "every 8-bit colour (PNG, PLY) 12% darker"),
    Mutation(
        "significance-bound-20x-small",
        "src/discontinuity/significance.cpp",
        "return std::min(1.0, e.area / (kPi * h * h));",
        "return std::min(1.0, e.area / (kPi * h * h)) / 20;",
        "test_transport", "Significance.*",
        "the bound on what an occluder can take away 20 times too small"),
    Mutation(
        "mesher-fallback-aborts",
        "src/mesh/face_triangulation.cpp",
        "    ++result.stats.faces_without_constraint_splitting;",
        "    PENUMBRA_CHECK(false);",
        "test_mesh", "*",
        "discontinuity mesher: meshing a face again without splitting constraints aborts",
        timeout=900),
    Mutation(
        "mesher-fallback-curves-uncut",
        "src/mesh/face_triangulation.cpp",
        "curve_on_boundary[i] ? 1 : std::max(1, int(std::ceil(length(pb - pa) / piece)));",
        "curve_on_boundary[i] ? 1 : 1 + 0 * int(std::ceil(length(pb - pa) / piece));",
        "test_mesh", "DiscontinuityMesh.StoppedRefinement*",
        "discontinuity mesher: the fallback keeps each critical edge whole, however long"),
    Mutation(
        "mesher-fallback-degrees-lost",
        "src/mesh/face_triangulation.cpp",
        "        degree.push_back(curve_degree[i]);",
        "        degree.push_back(2 + 0 * curve_degree[i]);",
        "test_mesh", "DiscontinuityMesh.StoppedRefinement*",
        "discontinuity mesher: the fallback's element edges on curves all degree 2"),
    Mutation(
        "uniform-boundary-pieces-too-long",
        "src/mesh/uniform_mesher.cpp",
        "std::max(1, int(std::ceil(len / (kPieceLength * max_edge))));",
        "std::max(1, int(std::ceil(len / (2 * kPieceLength * max_edge))));",
        "test_mesh", "UniformMesh.*",
        "uniform mesher: boundary pieces up to sqrt(2) max_edge, which meshing without boundary "
        "splitting (step 4) keeps as element edges",
        timeout=900),
    Mutation(
        "box-hidden-without-edge-crossing",
        "src/geometry/polygon2_cgal.cpp",
        "if (segments_meet(local[j], local[i], hull[k], hull[(k + 1) % n])) return false;",
        "if (false && segments_meet(local[j], local[i], hull[k], hull[(k + 1) % n])) return false;",
        "test_geometry", "BoxHidden*",
        "a box counts as hidden by a polygon even when their outlines cross"),
    Mutation(
        "box-hidden-without-edge-crossing-hierarchy",
        "src/geometry/polygon2_cgal.cpp",
        "if (segments_meet(local[j], local[i], hull[k], hull[(k + 1) % n])) return false;",
        "if (false && segments_meet(local[j], local[i], hull[k], hull[(k + 1) % n])) return false;",
        "test_output", "HierarchicalTransport.NodesHidden*",
        "the same, seen through the hierarchical transport's hidden nodes"),
    Mutation(
        "faint-pairs-traced-with-no-rays",
        "src/transport/hierarchical_walk.cpp",
        "if (per_element == 1 && 1024 * f * w <= 1) return 1;",
        "if (per_element == 1 && 1024 * f * w <= 1) return 0;",
        "test_output", "HierarchicalTransport.FaintLight*",
        "near-field pairs whose weighted share is under one ray are taken as unoccluded"),
    Mutation(
        "faint-nodes-reach-exponent-1",
        "src/transport/hierarchical_walk.cpp",
        "std::pow(ratio, -0.25)",
        "std::pow(ratio, -1.0)",
        "test_transport", "HierarchicalReach.*",
        "dim nodes linked at tolerance (R_ref / R)^1 instead of ^(1/4)"),
    Mutation(
        "group-link-on-majority",
        "src/transport/receiver_groups.cpp",
        "    if (seen > 0 && free == seen) out.links.push_back(b);",
        "    if (seen > 0 && 2 * free > seen) out.links.push_back(b);",
        "test_transport", "ReceiverGroups.*",
        "a receiver group links a node for all its points when most of its rays are free, not all"),
    Mutation(
        "two-pass-gathers-first-bounce",
        "src/pipeline/pipeline.cpp",
        "  const transport::PointGather gather(scene, global, nullptr, rays, at, r.reflected,",
        "  const transport::PointGather gather(scene, global, nullptr, rays, at, e,",
        "test_output", "TwoPass.*",
        "the final gather reads the global pass's first bounce rho H_direct in place of its solved R"),
    Mutation(
        "two-pass-centroid-direct",
        "src/pipeline/pipeline.cpp",
        "    if (means[std::size_t(i)][0] >= 0) g.direct[std::size_t(i)] = means[std::size_t(i)];",
        "    if (false && means[std::size_t(i)][0] >= 0) g.direct[std::size_t(i)] = means[std::size_t(i)];",
        "test_output", "TwoPass.*",
        "the global pass samples the direct light at its elements' centroids instead of taking its mean"),
    Mutation(
        "gather-cache-distance-ignored",
        "src/pipeline/gather_cache.cpp",
        "          std::clamp(options.accuracy * distance, options.smallest_reach, spacing);",
        "          std::clamp(spacing + 0 * distance, options.smallest_reach, spacing);",
        "test_pipeline", "GatherCache.*",
        "every record of the gather cache reaches a whole global element, whatever it sees"),
    Mutation(
        "gather-cache-weighted-mean",
        "src/pipeline/gather_cache.cpp",
        "  return {true, out};",
        "  return {true, y_mean};",
        "test_pipeline", "GatherCache.*",
        "the gather cache interpolates by the records' weighted mean instead of their plane"),
    Mutation(
        "gather-cache-no-disagreement",
        "src/pipeline/gather_cache.cpp",
        "        radius[first + k] = std::min(radius[first + k], 0.5 * d);",
        "        (void)d;",
        "test_pipeline", "GatherCache.*",
        "records of the gather cache that disagree keep their reach"),
    Mutation(
        "gather-cache-no-clearance",
        "src/pipeline/pipeline.cpp",
        "    p.distance = std::min(p.distance, gather.clearance(x[std::size_t(i)], n, f));",
        "",
        "test_output", "TwoPass.TheGatherCache*",
        "the gather cache trusts the harmonic mean distance alone, which counts only what a point sees"),
    Mutation(
        "proximity-behind-counts",
        "src/mesh/proximity_size.cpp",
        "          if (!in_front) return;",
        "",
        "test_mesh", "ProximitySize.*",
        "the global mesh's grading counts faces behind a face's plane (a box's own sides)"),
    Mutation(
        "global-mesh-uniform",
        "src/pipeline/pipeline.cpp",
        "      mesh::proximity_size(scene, o.indirect_mesh, kGlobalProximityRatio,\n"
        "                           kGlobalSmallestFraction * o.indirect_mesh),",
        "      mesh::SizeField{},",
        "test_output", "TwoPass.StoredRadiosity*",
        "the two-pass global mesh left uniform"),
    Mutation(
        "direct-means-fixed-split",
        "src/pipeline/pipeline.cpp",
        "    const int split = std::clamp(int(std::ceil(2 * longest / global_size)), kSplit, kMostSplit);",
        "    const int split = std::min(kSplit, std::clamp(int(std::ceil(2 * longest / global_size)), kSplit, kMostSplit));",
        "test_output", "TwoPass.ASharpPatch*",
        "fine elements straddling small global elements cut into 16 parts however small those are"),
    Mutation(
        "graded-criteria-max-size",
        "src/mesh/polygon_cdt.cpp",
        "          std::min(max_size, (*local)(Vec2((a.x() + b.x() + c.x()) / 3, (a.y() + b.y() + c.y()) / 3)));",
        "          std::min(max_size, max_size + 0 * (a.x() + b.x() + c.x()));",
        "test_mesh", "GradedMesh.*",
        "the mesher ignores the local size field"),
    Mutation(
        "packet-far-face-shared",
        "src/raytrace/ray_scene.cpp",
        "          ctx->face_b_of ? ctx->face_b_of[RTCRayN_id(args->ray, args->N, k)] : ctx->face_b;",
        "          ctx->face_b;",
        "test_raytrace", "RayScene.*",
        "a packet's rays ignore one far face for all instead of each its own"),
    Mutation(
        "power-bound-halved",
        "src/discontinuity/significance.cpp",
        "  return d2 > 0 ? std::min(bound, emitter_area * area / (kPi * d2)) : bound;",
        "  return d2 > 0 ? std::min(bound, emitter_area * area / (kPi * d2)) / 2 : bound;",
        "test_transport", "Significance.*",
        "the significance's power bound two times too small: shadows holding more than T of an element dropped"),
    Mutation(
        "global-mesh-ignores-contacts",
        "src/pipeline/pipeline.cpp",
        "      contacts);",
        "      std::vector<discontinuity::CriticalSegment>{});",
        "test_output", "TwoPass.TheFurnaceHolds*",
        "the global mesh of two passes straddles contacts: a buried part darkens what stands beside it"),
    Mutation(
        "uniform-constraints-dropped",
        "src/mesh/uniform_mesher.cpp",
        "    if (constraints) place_constraints();",
        "    if (constraints && false) place_constraints();",
        "test_mesh", "UniformMesh.Constraint*",
        "the uniform mesher ignores its constraint segments"),
    Mutation(
        "outline-ring-empty",
        "src/discontinuity/critical_culling.cpp",
        "      for (const int g : ctx.topology.vertices[std::size_t(v)].faces) ring.push_back(g);",
        "      for (const int g : ctx.topology.vertices[std::size_t(v)].faces) ring.push_back(f + 0 * g);",
        "test_transport", "Significance.*",
        "the power bound drops the faces around a kept face: the outline of its solid's shadow goes"),
    Mutation(
        "group-reach-unbounded",
        "src/transport/receiver_groups.cpp",
        "      g.radius <= kGroupReach * ratio(b) * distance)",
        "      g.radius <= 1e9 * ratio(b) * distance)",
        "test_transport", "ReceiverGroups.*",
        "a receiver group decides links by its rays whatever its size seen from the node"),
    Mutation(
        "group-hidden-from-centre",
        "src/transport/receiver_groups.cpp",
        "    return polygon_hidden_by_polygon(g.corners, corner, face.frame, face.local, margin);",
        "    return polygon_hidden_by_polygon(std::span<const Vec3>(&g.centre, 1), corner, face.frame, face.local, margin);",
        "test_transport", "ReceiverGroups.*",
        "a node is dropped for a receiver group when a face hides it from the group's centre only"),
    Mutation(
        "group-link-distance-from-centre",
        "src/transport/receiver_groups.cpp",
        "node.radius <= ratio(b) * (distance - g.radius)",
        "node.radius <= ratio(b) * distance",
        "test_transport", "ReceiverGroups.*",
        "a receiver group links a node small from its centre, not from every point"),
    Mutation(
        "group-cone-without-group-radius",
        "src/transport/receiver_groups.cpp",
        "    const ConeSide side = cone_side(node, g.centre - node.centroid, distance, node.radius + g.radius);",
        "    const ConeSide side = cone_side(node, g.centre - node.centroid, distance, node.radius);",
        "test_transport", "ReceiverGroups.*",
        "a cluster faces a receiver group when it faces the group's centre"),
    Mutation(
        "scene-hash-not-compared",
        "src/output/solution_io.cpp",
        "  if (now != s.scene_hash)\n",
        "  if (now != s.scene_hash && false)\n",
        "test_app", "OutputFolder.ASceneEdited*",
        "a solution is read back against an edited scene without complaint"),
    Mutation(
        "sliver-corner-check-off",
        "src/mesh/uniform_mesher.cpp",
        "constexpr double kSliverCornerDegrees = 1;",
        "constexpr double kSliverCornerDegrees = 0;",
        "test_mesh", "*Sliver*",
        "slivers go to CGAL's refinement again (it used to crash or run out of memory)",
        timeout=60, memory_limit_mb=4000),
    Mutation(
        "proximity-curves-dropped",
        "src/discontinuity/critical.cpp",
        "    out.insert(out.end(), near.begin(), near.end());\n",
        "    (void)near;\n",
        "test_output", "ProximityCurves.*",
        "the outlines of faces hovering close over others are not given to the mesher"),
    Mutation(
        "proximity-rings-dropped",
        "src/discontinuity/contact.cpp",
        "for (double gaps = kProximityStrip; gaps >= kProximityInnermostRing; gaps /= 2)",
        "for (double gaps = kProximityStrip; gaps < 0; gaps /= 2)",
        "test_output", "ProximityCurves.*",
        "the outline alone, without the rings that keep DOFs off its steep part"),
    Mutation(
        "proximity-inner-rings-dropped",
        "src/discontinuity/contact.cpp",
        "for (double gaps = kProximityStrip; gaps >= kProximityInnermostRing; gaps /= 2)",
        "for (double gaps = kProximityStrip; gaps >= kProximityStrip; gaps /= 2)",
        "test_output", "ProximityCurves.Rings*",
        "the rings 4 gaps out and in alone, without those at 2 and 1 gaps that follow the light's bend"),
    Mutation(
        "proximity-tilt-ignored",
        "src/discontinuity/contact.cpp",
        "if (hi - lo <= tolerance) std::fill(gap.begin(), gap.end(), gap[0]);",
        "std::fill(gap.begin(), gap.end(), gap[0]);",
        "test_output", "ProximityCurves.RingsAroundATiltedLamp*",
        "under a tilted face the rings are offset by the gap at its first vertex everywhere"),
    Mutation(
        "ev-wedges-of-emitter-vertex-0-dropped",
        "src/discontinuity/critical_wedges.cpp",
        "for (int j = 0; j < n; ++j) {\n      const Vec3& apex = e.vertices[std::size_t(j)];",
        "for (int j = 1; j < n; ++j) {\n      const Vec3& apex = e.vertices[std::size_t(j)];",
        "test_pipeline", "DiscontinuityPipeline.OneViewPerCellOnEveryFaceOfTheShippedScenes",
        "the EV wedges of one emitter vertex are left out of the critical curves"),
    Mutation(
        "fan-grids-off",
        "src/mesh/face_mesher_internal.h",
        "constexpr double kFanSectorDegrees = 5;",
        "constexpr double kFanSectorDegrees = 360;",
        "test_pipeline", "DiscontinuityPipeline.CornellBoxDirectLightAtTheBlocksFeet",
        "no polar grid at the fan apices (the feet of the blocks' vertical edges)"),
    Mutation(
        "free-ends-of-contact-lines-not-apices",
        "src/mesh/fan_grids.cpp",
        "if (jumps.empty() || ending < 2 || ending_two < 1) continue;",
        "if (jumps.size() < 2 || ending < 2 || ending_two < 1) continue;",
        "test_pipeline", "DiscontinuityPipeline.PanelStandingOnTheFloorDirectLightAtItsEnds",
        "no polar grid where the contact line of a panel standing on the floor ends"),
    Mutation(
        "exposure-percentile-by-element-count",
        "src/output/field.cpp",
        "      v.push_back({b, el.area});",
        "      v.push_back({b, 1.0});",
        "test_output", "Srgb.AutomaticExposureIsAPercentileByArea",
        "the automatic exposure counts elements instead of area"),
    Mutation(
        "strip-layers-every-strip-skipped",
        "src/mesh/thin_parts.cpp",
        "    if (layers < 2) continue;",
        "    if (layers < 2 || true) continue;",
        "test_pipeline", "StripLayers.*",
        "no strip gets layers (every one skipped as if its light were flat)"),
    Mutation(
        "eee-every-third-piece-dropped",
        "src/discontinuity/eee.cpp",
        "        if (!(length(kept_points[k + 1] - kept_points[k]) > tol.length)) continue;",
        "        if (!(length(kept_points[k + 1] - kept_points[k]) > tol.length) || k % 3 == 2) continue;",
        "test_discontinuity", "EeeEvents.*",
        "every third piece of each EEE polyline left out"),
    Mutation(
        "eee-occluder-order-reversed",
        "src/discontinuity/eee_tracing.cpp",
        "if (!(l.la > 0 && l.lb > l.la)) return false;",
        "if (!(l.la > 0 && l.lb < l.la)) return false;",
        "test_discontinuity", "EeeEvents.*",
        "EEE lines taken with occluder edge b before a"),
    Mutation(
        "eee-narrow-fan-angles-without-rings",
        "src/mesh/fan_grids.cpp",
        "if (sectors < 2 && !lo.polyline && !hi.polyline) continue;",
        "if (sectors < 2) continue;",
        "test_pipeline", "DiscontinuityPipeline.CornellBoxDirectLightAtTheBlocksFeet",
        "no fan rings in an angle narrower than a sector with an EEE polyline on one side"),
    Mutation(
        "gather-off-faces-skips-clusters",
        "src/transport/hierarchical_internal.h",
        "if (r.face >= 0 && node.face == r.face) return Visit::kSkip;",
        "if (node.face == r.face) return Visit::kSkip;",
        "test_transport", "PointGather.*",
        "a point on no face (a work plane) takes every cluster of several faces for coplanar"),
    Mutation(
        "no-ray-for-the-part-in-front",
        "src/transport/transport.cpp",
        "if (weight_sum == 0 && detail::point_in_front(x, n, a, b, c, tn, y) > 0)\n    return",
        "if (false && detail::point_in_front(x, n, a, b, c, tn, y) > 0)\n    return",
        "test_transport", "PointGather.*",
        "an element crossing the tangent plane is taken for hidden when no sample fell in front"),
    Mutation(
        "eee-proof-range",
        "src/discontinuity/eee_visibility.cpp",
        "lo = std::max(0.0, std::min(u0, u1) - kProofMargin);\n"
        "  hi = std::min(1.0, std::max(u0, u1) + kProofMargin);",
        "lo = std::max(0.0, u0 - kProofMargin);\n"
        "  hi = std::min(1.0, u0 + 0 * u1 + kProofMargin);",
        "test_discontinuity", "EeeEvents.CullsLeaveTheSegmentsOfRandomClutter",
        "the EEE triple proof takes a piece's lines to meet a at u_a(t0) only, not up to u_a(t1)"),
    Mutation(
        "eee-shaft-three-corners",
        "src/discontinuity/eee_visibility.cpp",
        "  for (int i = 0; i < 2; ++i)\n    for (int j = 0; j < 2; ++j) {",
        "  for (int i = 0; i < 1; ++i)\n    for (int j = 0; j < 2; ++j) {",
        "test_discontinuity", "EeeEvents.CullsLeaveTheSegmentsOfRandomClutter",
        "a face taken to block a whole EEE shaft from the crossings of the segments from p0 only"),
    Mutation(
        "hidden-occluders-without-edge-crossing",
        "src/geometry/polygon2_cgal.cpp",
        "if (segments_meet(local[j], local[i], hull[k], hull[(k + 1) % n])) return false;",
        "if (false && segments_meet(local[j], local[i], hull[k], hull[(k + 1) % n])) return false;",
        "test_discontinuity", "HiddenOccluders.*",
        "the same, seen through the critical curves' hidden occluders (a wall with a door hides what is seen through the door)"),
    Mutation(
        "hidden-occluders-from-one-apex",
        "src/geometry/polygon2_cgal.cpp",
        "  for (std::size_t i = 0; i < from.size(); ++i)\n    for (std::size_t j = 0; j < target.size(); ++j)\n      projected.push_back(",
        "  for (std::size_t i = 0; i < 1; ++i)\n    for (std::size_t j = 0; j < target.size(); ++j)\n      projected.push_back(",
        "test_discontinuity", "HiddenOccluders.*",
        "an occluder taken for hidden from the whole light when it is hidden from the light's first vertex"),
    Mutation(
        "mean-correction-twelfth",
        "src/basis/mean_correction.cpp",
        "cx.emplace_back(e, v, (c.x - q[k].x) / 8);",
        "cx.emplace_back(e, v, (c.x - q[k].x) / 12);",
        "test_basis", "MeanCorrection.*",
        "the mean correction's x part two thirds of what the Hermite midpoints add"),
    Mutation(
        "mean-correction-mean-gradients-only",
        "src/basis/mean_correction.cpp",
        "if (patch.size() >= kMinFitPoints && scale > 0) {",
        "if (false && patch.size() >= kMinFitPoints && scale > 0) {",
        "test_basis", "MeanCorrection.*",
        "the gradients at the DOFs from the mean of their elements' P1 gradients, one-sided at a face's edge"),
    Mutation(
        "mean-correction-not-in-the-sweeps",
        "src/transport/hierarchical.cpp",
        "if (t.mean_correction) t.hierarchy->gather(t.mean_correction->corrected(r), g);",
        "if (false) t.hierarchy->gather(t.mean_correction->corrected(r), g);",
        "test_output", "LinearElements.*",
        "the hierarchical solve gathers the plain chord although the solution says it is corrected"),
    Mutation(
        "mean-correction-not-in-probe",
        "src/output/probe.cpp",
        "if (!so.mean_corrected || so.reflected.empty())",
        "if (true || so.reflected.empty())",
        "test_output", "LinearElements.*",
        "probe and grid gather the plain chord of a corrected solution"),
]


class Interrupted(Exception):
    pass


def on_signal(signum, frame):
    raise Interrupted(signal.Signals(signum).name)


def rel(path):
    return os.path.join(ROOT, path)


def build(target, log):
    """Builds one target; True on success."""
    r = subprocess.run(["cmake", "--build", BUILD, "--target", target],
                       cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    with open(log, "a") as f:
        f.write(r.stdout)
    return r.returncode == 0


def run_tests(m):
    """Runs m's binary with its filter: (outcome, seconds), outcome one of
    passed, failed, crashed (signal N), timeout."""
    limit = m.memory_limit_mb

    def limits():
        os.setsid()  # its own process group, killed whole on a timeout
        if limit:
            b = limit * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_AS, (b, b))

    cmd = [os.path.join(BUILD, "tests", m.binary), "--gtest_filter=" + m.gtest_filter]
    start = time.monotonic()
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True, preexec_fn=limits)
    try:
        out, _ = p.communicate(timeout=m.timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        return "timeout", time.monotonic() - start, ""
    except BaseException:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        raise
    seconds = time.monotonic() - start
    if "Running 0 tests from" in out:
        return "no tests", seconds, out
    if p.returncode == 0:
        return "passed", seconds, out
    if p.returncode < 0:
        return "crashed (%s)" % signal.Signals(-p.returncode).name, seconds, out
    if "[  FAILED  ]" not in out:
        return "crashed (exit %d)" % p.returncode, seconds, out
    return "failed", seconds, out


def failed_tests(out):
    names = []
    for line in out.splitlines():
        if line.startswith("[  FAILED  ] ") and "," not in line and "listed below" not in line:
            name = line[len("[  FAILED  ] "):].split(" ")[0]
            if name not in names:
                names.append(name)
    return names


def apply(m):
    path = rel(m.file)
    with open(path) as f:
        text = f.read()
    count = text.count(m.original)
    if count != 1:
        raise SystemExit("%s: the snippet occurs %d times in %s (must be once)"
                         % (m.name, count, m.file))
    with open(path, "w") as f:
        f.write(text.replace(m.original, m.replacement))
    return text


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", action="append", default=[], help="run this mutation only")
    ap.add_argument("--list", action="store_true", help="list the mutations")
    ap.add_argument("--no-baseline", action="store_true",
                    help="skip running the filters on the unchanged build first")
    ap.add_argument("--log", default=os.path.join(BUILD, "mutation.log"))
    args = ap.parse_args()
    if args.list:
        for m in MUTATIONS:
            print("%-44s %s" % (m.name, m.what))
        return 0
    chosen = MUTATIONS
    if args.only:
        names = {m.name for m in MUTATIONS}
        for n in args.only:
            if n not in names:
                raise SystemExit("no mutation named %s (see --list)" % n)
        chosen = [m for m in MUTATIONS if m.name in args.only]
    files = sorted({m.file for m in chosen})
    if subprocess.run(["git", "diff", "--quiet", "--"] + files, cwd=ROOT).returncode != 0:
        raise SystemExit("a file to mutate has uncommitted changes: commit or stash them first")
    tree_clean = subprocess.run(["git", "diff", "--quiet"], cwd=ROOT).returncode == 0
    for m in chosen:  # refuse before changing anything
        with open(rel(m.file)) as f:
            c = f.read().count(m.original)
        if c != 1:
            raise SystemExit("%s: the snippet occurs %d times in %s (must be once)"
                             % (m.name, c, m.file))
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGHUP, on_signal)
    open(args.log, "w").close()
    rows = []
    touched = set()
    try:
        baseline = {}
        if not args.no_baseline:
            for target in sorted({m.binary for m in chosen}):
                if not build(target, args.log):
                    raise SystemExit("%s does not build unchanged (see %s)" % (target, args.log))
            for m in chosen:
                key = (m.binary, m.gtest_filter)
                if key not in baseline:
                    outcome, seconds, _ = run_tests(m)
                    baseline[key] = outcome
                    print("baseline %s --gtest_filter=%s: %s (%.1f s)"
                          % (m.binary, m.gtest_filter, outcome, seconds), flush=True)
        for m in chosen:
            original = apply(m)
            touched.add(m.binary)
            try:
                if not build(m.binary, args.log):
                    rows.append((m, "build failed", 0.0, []))
                    print("%s: build failed (see %s)" % (m.name, args.log), flush=True)
                    continue
                outcome, seconds, out = run_tests(m)
                with open(args.log, "a") as f:
                    f.write("==== %s\n%s\n" % (m.name, out))
                rows.append((m, outcome, seconds, failed_tests(out)))
                print("%s: %s (%.1f s)" % (m.name, outcome, seconds), flush=True)
            finally:
                with open(rel(m.file), "w") as f:
                    f.write(original)
    except (KeyboardInterrupt, Interrupted) as e:
        print("interrupted (%s): the originals are back" % (e or "SIGINT"), file=sys.stderr)
    finally:
        # The mutated files are as committed; so is the whole tree if it was
        # before the run.
        clean = subprocess.run(["git", "diff", "--quiet", "--"] + files, cwd=ROOT).returncode == 0
        if tree_clean:
            clean = clean and subprocess.run(["git", "diff", "--quiet"], cwd=ROOT).returncode == 0
    if touched:  # leave the build as the sources are
        for target in sorted(touched):
            build(target, args.log)

    print()
    print("| mutation | file | test binary, filter | baseline | result | time | tests that failed |")
    print("|---|---|---|---|---|---|---|")
    killed = 0
    for m, outcome, seconds, failed in rows:
        verdict = {"passed": "SURVIVED", "failed": "killed"}.get(outcome, outcome)
        if outcome.startswith("crashed") or outcome == "timeout":
            verdict = "killed: " + outcome
        killed += verdict.startswith("killed")
        base = baseline.get((m.binary, m.gtest_filter), "-")
        names = ", ".join(failed[:3]) + (" …" if len(failed) > 3 else "")
        print("| %s | %s | %s %s | %s | %s | %.1f s | %s |"
              % (m.name, m.file, m.binary, m.gtest_filter, base, verdict, seconds, names))
    print()
    print("%d of %d killed" % (killed, len(rows)))
    if not clean:
        print("the working tree differs from git after the run (git diff)", file=sys.stderr)
        return 2
    bad_baseline = [k for k, v in baseline.items() if v != "passed"]
    return 0 if killed == len(rows) and len(rows) == len(chosen) and not bad_baseline else 1


if __name__ == "__main__":
    sys.exit(main())
