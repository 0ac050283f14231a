// Thin parts of a constrained domain (cdt.h, kThinFraction and
// kStripLayerExponent say what they are for): strips narrower than about
// 2h between two constraints and the tips of input angles under 60 degrees.
// Delaunay refinement (cdt.h, refine_outside_thin_parts) does not refine
// their triangles for angle and fills strips with layers.
#pragma once

#include <array>
#include <functional>
#include <vector>

#include "geometry/vec.h"
#include "mesh/cdt.h"

namespace penumbra::mesh {

class ThinParts {
 public:
  ThinParts(const CdtInput& input, double h);
  bool contains(const Vec2& x) const { return find(x, nullptr); }
  // The narrowest thin part at x: its width there (the distances from x to
  // its two constraints, added) and the unit normal across it.
  struct Strip {
    double width = 0;
    Vec2 normal;
    // x is nearer than kEndColumnAspect widths (along them) to an end of one
    // of the two constraints: where a strip begins or ends, at a corner of
    // a shadow or where curves cross, no longer a strip.
    bool end = false;
  };
  bool find(const Vec2& x, Strip* strip) const;
  // Columns of layer points across thin strips (kStripLayerExponent above).
  // From each feature f, columns kLayerColumnSpacing * max_edge apart along
  // it (and graded towards an end no feature goes on from): the normal from
  // a column's foot on f, on each side, to the first feature g it meets
  // within 2h; when f and g meet at under kThinAngleDegrees, that normal
  // divided into k equal parts, w its length (only from the lower-numbered
  // feature of the two, so that a strip is filled once). Not all are inside
  // the domain: the caller keeps those that are.
  // A column that continues the one before it in the list (along the same
  // side of f, to the same g, with as many layers) is joined to it by rows:
  // the caller constrains the segments between their inner points, j-th to
  // j-th. Without them the Delaunay triangulation of two columns a long way
  // apart compared with their length fans out from one point of each
  // instead of following the layers.
  struct Column {
    std::array<Vec2, 2> feet;  // on f and on g
    std::vector<Vec2> inner;   // between them, from f to g
    int strip = -1;            // g
    double gap = 0;            // between consecutive points of the column
    bool continues = false;
  };
  // V, the light's scale, is the largest of *light_scale and the light at
  // the columns' points, returned in *light_scale. No light: no columns.
  // background_miss > 0: the rest of the face's miss, measured, in place of
  // V max_edge^2 / (4 D^2). light_samples, if given: the same light at a
  // place's five points at once (CdtInput::light_samples).
  std::vector<Column> layer_columns(
      double max_edge, double diameter, const std::function<double(const Vec2&)>& light,
      double* light_scale, double background_miss = 0,
      const std::function<void(const Vec2*, std::size_t, double*)>& light_samples = {}) const;
  // Whether the closed segment a-b meets a feature (walking the cells it
  // passes through; a must lie in the input points' bounding box).
  bool crosses(const Vec2& a, const Vec2& b) const;

 private:
  double h;
  std::vector<std::array<Vec2, 2>> features;
  // Per feature end (2 f: its first point, 2 f + 1: its second): another
  // feature goes on straight from it, so no strip ends there.
  std::vector<bool> goes_on;
  // A uniform grid listing, per cell, the features that pass within
  // `margin` (rounding's scale) of it (CSR). Cells are about as wide as a
  // feature is long, so that searches look at the features near their
  // answer (ThinParts::find, layer_columns), not at all within h.
  Vec2 lo;
  double cell = 1, margin = 0;
  int nx = 1, ny = 1;
  std::vector<int> start, cells;
  int column(double x) const;
  int row(double y) const;
  // Calls visit(feature) for the features listed in the cells the segment
  // q -> q + e passes through, cell by cell from q (a feature may come more
  // than once), until visit returns false or the next cell starts beyond
  // the parameter *until (0 at q, 1 at q + e; visit may lower it). Every
  // feature that meets the segment at a parameter up to *until is visited.
  // q must lie in the input points' bounding box (the grid's).
  template <class Visit>
  void walk(const Vec2& q, const Vec2& e, const double* until, Visit&& visit) const;
};

}  // namespace penumbra::mesh
