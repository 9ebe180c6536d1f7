#include "alexcore/algorithms.hpp"

namespace alexcore {

const MatrixX& crba(const Model& model, Data& data, const VectorX& q) {
  forward_kinematics(model, data, q);
  for (int i = 0; i < model.nbodies(); ++i) data.Ycrb[i] = model.bodies[i].inertia;
  MatrixX& M = data.M;
  M.setZero(model.nv, model.nv);
  for (int i = model.nbodies() - 1; i >= 0; --i) {
    const Joint& ji = model.joints[i];
    // Column c of joint i: the composite body's force for motion S_c, then the
    // same force seen from each ancestor k, projected onto k's motions.
    for (int c = 0; c < ji.nv; ++c) {
      const int col = ji.idx_v + c;
      Force F = data.Ycrb[i] * Motion(data.S[i].col(c));
      joint_project(ji, data.S[i], F, M.col(col));
      for (int k = i; model.joints[k].parent >= 0;) {
        F = data.liMi[k].act_force(F);
        k = model.joints[k].parent;
        const Joint& jk = model.joints[k];
        joint_project(jk, data.S[k], F, M.col(col));
        for (int r = jk.idx_v; r < jk.idx_v + jk.nv; ++r) M(col, r) = M(r, col);
      }
    }
    for (int r = ji.idx_v; r < ji.idx_v + ji.nv; ++r)  // the diagonal block exactly symmetric
      for (int c = r + 1; c < ji.idx_v + ji.nv; ++c) M(r, c) = M(c, r) = 0.5 * (M(r, c) + M(c, r));
    if (ji.parent >= 0) data.Ycrb[ji.parent] += data.Ycrb[i].transformed(data.liMi[i]);
  }
  return M;
}

}  // namespace alexcore
