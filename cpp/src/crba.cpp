#include "alexcore/algorithms.hpp"

namespace alexcore {

const MatrixX& crba(const Model& model, Data& data, const VectorX& q) {
  forward_kinematics(model, data, q);
  for (int i = 0; i < model.nbodies(); ++i) data.Yc[i] = model.bodies[i].inertia.matrix();
  data.M.setZero(model.nv, model.nv);
  for (int i = model.nbodies() - 1; i >= 0; --i) {
    const Joint& ji = model.joints[i];
    if (ji.nv > 0) {
      Matrix6x F = data.Yc[i] * data.S[i];
      const MatrixX Mii = data.S[i].transpose() * F;
      data.M.block(ji.idx_v, ji.idx_v, ji.nv, ji.nv) = 0.5 * (Mii + Mii.transpose());
      for (int k = i; model.joints[k].parent >= 0;) {
        for (int c = 0; c < ji.nv; ++c) F.col(c) = data.liMi[k].act_force(F.col(c));
        k = model.joints[k].parent;
        const Joint& jk = model.joints[k];
        if (jk.nv == 0) continue;
        const MatrixX block = data.S[k].transpose() * F;
        data.M.block(jk.idx_v, ji.idx_v, jk.nv, ji.nv) = block;
        data.M.block(ji.idx_v, jk.idx_v, ji.nv, jk.nv) = block.transpose();
      }
    }
    if (ji.parent >= 0) {
      const Matrix6 B = data.liMi[i].inverse().action();
      data.Yc[ji.parent] += B.transpose() * data.Yc[i] * B;
    }
  }
  return data.M;
}

}  // namespace alexcore
