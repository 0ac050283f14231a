#include "pipeline/solution.h"

namespace penumbra::pipeline {

int unknown_count(const Solution& s) {
  return basis::solves_on_dofs(s.options.basis) ? s.dofs.count() : int(s.mesh.elements.size());
}
int unknown_face(const Solution& s, int i) {
  return basis::solves_on_dofs(s.options.basis) ? s.dofs.face[i] : s.mesh.elements[i].face;
}
double unknown_weight(const Solution& s, int i) {
  return basis::solves_on_dofs(s.options.basis) ? s.dofs.support_area[i] : s.mesh.elements[i].area;
}

}  // namespace penumbra::pipeline
