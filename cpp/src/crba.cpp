// The composite rigid-body algorithm in the world frame, as Pinocchio's crba:
// the composite inertias add without transforms, and each joint's rows over
// its subtree are one product with the world motion columns data.J, which
// forward kinematics already holds.
#include "alexcore/algorithms.hpp"
#include "composite_rows.hpp"

namespace alexcore {

const MatrixX& crba(const Model& model, Data& data, const VectorX& q) {
  forward_kinematics(model, data, q);
  const int n = model.nbodies();
  for (int i = 0; i < n; ++i) data.oYcrb[i] = model.bodies[i].inertia.transformed(data.oMi[i]).matrix();
  // Only ancestor-descendant pairs are filled; the rest stay zero.
  data.M.setZero(model.nv, model.nv);
  for (int i = n - 1; i >= 0; --i) {
    const Joint& j = model.joints[i];
    if (j.nv > 0) composite_rows(data, data.oYcrb[i], j.idx_v, j.nv, data.nv_subtree[i]);
    if (j.parent >= 0) data.oYcrb[j.parent] += data.oYcrb[i];
  }
  data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose();
  return data.M;
}

}  // namespace alexcore
