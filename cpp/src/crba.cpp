#include "alexcore/algorithms.hpp"

namespace alexcore {

const MatrixX& crba(const Model& model, Data& data, const VectorX& q) {
  forward_kinematics(model, data, q);
  for (int i = 0; i < model.nbodies(); ++i) data.Yc[i] = model.bodies[i].inertia.matrix();
  data.M.setZero(model.nv, model.nv);
  Matrix6x F;
  for (int i = model.nbodies() - 1; i >= 0; --i) {
    const Joint& ji = model.joints[i];
    const int iv = ji.idx_v, ni = ji.nv;
    if (ni > 0) {
      F.noalias() = data.Yc[i] * data.S[i];
      data.M.block(iv, iv, ni, ni).noalias() = data.S[i].transpose() * F;
      for (int r = 0; r < ni; ++r)  // exactly symmetric
        for (int c = r + 1; c < ni; ++c)
          data.M(iv + r, iv + c) = data.M(iv + c, iv + r) = 0.5 * (data.M(iv + r, iv + c) + data.M(iv + c, iv + r));
      for (int k = i; model.joints[k].parent >= 0;) {
        for (int c = 0; c < ni; ++c) F.col(c) = data.liMi[k].act_force(F.col(c));
        k = model.joints[k].parent;
        const Joint& jk = model.joints[k];
        if (jk.nv == 0) continue;
        auto block = data.M.block(jk.idx_v, iv, jk.nv, ni);
        block.noalias() = data.S[k].transpose() * F;
        data.M.block(iv, jk.idx_v, ni, jk.nv) = block.transpose();
      }
    }
    if (ji.parent >= 0) {
      const Matrix6 B = data.liMi[i].inverse().action();
      data.Yc[ji.parent].noalias() += B.transpose() * data.Yc[i] * B;
    }
  }
  return data.M;
}

}  // namespace alexcore
