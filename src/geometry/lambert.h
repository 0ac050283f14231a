// Lambert's closed form for the form factor from a differential area to a
// polygon (J. H. Lambert, Photometria, 1760; see also Baum, Rushmeier and
// Winget, "Improving radiosity solutions through the use of analytically
// determined form-factors", SIGGRAPH 1989):
//   F = 1/(2 pi) * sum_k  gamma_k  n . (r_k x r_k+1) / |r_k x r_k+1|
// where gamma_k is the angle subtended at x by edge k.
#pragma once

#include <vector>

#include "geometry/vec.h"

namespace penumbra {

// Form factor from a differential area at `x` with unit normal `n` to the
// polygon `poly` (one-sided: zero if `x` is behind the polygon's plane). The
// part of the polygon below x's tangent plane is clipped away first.
double point_polygon_form_factor(const Vec3& x, const Vec3& n, const std::vector<Vec3>& poly);

// The contour sum alone, without the one-sided test or clipping, signed so that
// a polygon whose front faces x gives a positive value. Linear in the contour:
// the factor of a polygon with holes is the outer contour's minus the holes'.
double lambert_contour_sum(const Vec3& x, const Vec3& n, const std::vector<Vec3>& contour);

// The term of the directed edge a -> b in that sum: the factor of a polygon
// wholly in front of x's tangent plane is the sum of the terms of its
// counter-clockwise boundary edges, so that of a union of such polygons
// sharing edges is the sum over the edges that are not shared.
double lambert_edge_term(const Vec3& x, const Vec3& n, const Vec3& a, const Vec3& b);

}  // namespace penumbra
