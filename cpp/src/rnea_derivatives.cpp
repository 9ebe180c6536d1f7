// Analytical derivatives of the recursive Newton-Euler algorithm (Carpentier &
// Mansard, "Analytical derivatives of rigid body dynamics algorithms", RSS 2018),
// in the world frame as Pinocchio's computeRNEADerivatives: one forward pass
// for the world motions and their q- and v-derivatives per joint column, one
// backward pass that accumulates composite inertias and forces and fills the
// rows of each joint and of its subtree.
#include "alexcore/algorithms.hpp"
#include "composite_rows.hpp"

namespace alexcore {

namespace {
// The matrix of m -> v x m (minus its transpose is that of f -> v x* f).
Matrix6 motion_cross_matrix(const Motion& v) {
  Matrix6 X = Matrix6::Zero();
  X.topLeftCorner<3, 3>() = X.bottomRightCorner<3, 3>() = skew(v.tail<3>());
  X.topRightCorner<3, 3>() = skew(v.head<3>());
  return X;
}
// The matrix of m -> m x* h, h a momentum.
Matrix6 momentum_cross_matrix(const Force& h) {
  Matrix6 X = Matrix6::Zero();
  X.topRightCorner<3, 3>() = X.bottomLeftCorner<3, 3>() = -skew(h.head<3>());
  X.bottomRightCorner<3, 3>() = -skew(h.tail<3>());
  return X;
}

// Column c of the forward pass: the velocity and acceleration derivatives of
// the frame that column moves (velocity ov) with respect to q_c and v_c; the
// frame's parent moves with ov_parent and oa_gf_parent.
void column_derivatives(Data& data, int c, const Motion& ov, const Motion& ov_parent, const Motion& oa_gf_parent) {
  const Motion Jc = data.J.col(c);
  data.dJ.col(c) = cross_motion(ov, Jc);
  data.dVdq.col(c) = cross_motion(ov_parent, Jc);
  data.dAdq.col(c) = cross_motion(oa_gf_parent, Jc) + cross_motion(ov_parent, data.dVdq.col(c));
  data.dAdv.col(c) = data.dJ.col(c) + data.dVdq.col(c);
}

// Columns c0 .. c0 + nc of the backward pass (one joint, or one hinge of a
// universal joint), whose subtree spans the ns columns from c0; Y, dY and of
// are the subtree's composite inertia, its variation and its force.
void backward_columns(Data& data, const Matrix6& Y, const Matrix6& dY, const Force& of, int c0, int nc, int ns) {
  // lazyProduct: every product here has an inner dimension of 6, below where
  // Eigen's blocked (packing) kernel pays off.
  const int below = c0 + nc, nb = ns - nc;
  const auto Jc = data.J.middleCols(c0, nc);
  data.tau.segment(c0, nc).noalias() = Jc.transpose() * of;
  composite_rows(data, Y, c0, nc, ns);  // dFda = Y J and M

  data.dFdq.middleCols(c0, nc).noalias() =
      Y.lazyProduct(data.dAdq.middleCols(c0, nc)) + dY.lazyProduct(data.dVdq.middleCols(c0, nc));
  data.dYtJ.middleCols(c0, nc).noalias() = dY.transpose().lazyProduct(Jc);
  // Rows below, these columns: the subtree below moves as a rigid body with q_c.
  data.dtau_dq.block(below, c0, nb, nc).noalias() =
      data.dFda.middleCols(below, nb).transpose().lazyProduct(data.dAdq.middleCols(c0, nc)) +
      data.dYtJ.middleCols(below, nb).transpose().lazyProduct(data.dVdq.middleCols(c0, nc));
  data.dtau_dq.block(c0, c0, nc, ns).noalias() = Jc.transpose().lazyProduct(data.dFdq.middleCols(c0, ns));
  // For the columns above: the subtree's force turns with q_c.
  for (int c = c0; c < below; ++c) data.dFdq.col(c) += cross_force(data.J.col(c), of);

  data.dFdv.middleCols(c0, nc).noalias() = dY.lazyProduct(Jc) + Y.lazyProduct(data.dAdv.middleCols(c0, nc));
  data.dtau_dv.block(below, c0, nb, nc).noalias() =
      data.dFda.middleCols(below, nb).transpose().lazyProduct(data.dAdv.middleCols(c0, nc)) +
      data.dYtJ.middleCols(below, nb).transpose().lazyProduct(Jc);
  data.dtau_dv.block(c0, c0, nc, ns).noalias() = Jc.transpose().lazyProduct(data.dFdv.middleCols(c0, ns));
}
}  // namespace

void rnea_derivatives(const Model& model, Data& data, const VectorX& q, const VectorX& v, const VectorX& a,
                      const std::vector<Force>* fext) {
  forward_kinematics(model, data, q, v, a);  // poses, data.J, body-frame v and a
  const int n = model.nbodies();
  Motion gravity = Motion::Zero();
  gravity.head<3>() = model.gravity;

  for (int i = 0; i < n; ++i) {
    const Joint& j = model.joints[i];
    const int p = j.parent;
    const SE3& oMi = data.oMi[i];
    const Motion& ov = data.ov[i] = oMi.act_motion(data.v[i]);
    data.oa_gf[i] = oMi.act_motion(data.a[i]) - gravity;
    Matrix6& Y = data.oYcrb[i] = oMi.act_inertia(model.bodies[i].inertia.matrix());
    data.oh[i] = Y * ov;
    data.of[i] = Y * data.oa_gf[i] + cross_force(ov, data.oh[i]);
    if (fext) data.of[i] -= oMi.act_force((*fext)[i]);
    // d(Y v)/dt along ov (ov x* Y - Y ov x = -A - A^T, A = (ov x)^T Y, Y symmetric), plus the
    // momentum term of v x* (Y v).
    const Matrix6 A = motion_cross_matrix(ov).transpose() * Y;
    data.doYcrb[i] = momentum_cross_matrix(data.oh[i]) - A - A.transpose();

    // Per column: the frame it moves and that frame's parent motion. A universal
    // joint is a chain of two hinges through a massless middle frame: its first
    // axis stays put when the second turns (S depends on q), which the
    // one-frame formulas would miss (docs/multibody.md).
    Motion ov_parent = p < 0 ? Motion(Motion::Zero()) : data.ov[p];
    Motion oa_gf_parent = p < 0 ? Motion(-gravity) : data.oa_gf[p];
    if (j.type == JointType::Universal) {
      const Motion J0 = data.J.col(j.idx_v);
      const Motion ov_moved = ov_parent + J0 * v[j.idx_v];
      column_derivatives(data, j.idx_v, ov_moved, ov_parent, oa_gf_parent);
      oa_gf_parent += cross_motion(ov_parent, J0) * v[j.idx_v] + J0 * a[j.idx_v];
      ov_parent = ov_moved;
      column_derivatives(data, j.idx_v + 1, ov, ov_parent, oa_gf_parent);
    } else {
      for (int c = j.idx_v; c < j.idx_v + j.nv; ++c) column_derivatives(data, c, ov, ov_parent, oa_gf_parent);
    }
  }

  // Only ancestor-descendant pairs are filled below; the rest stay zero.
  data.dtau_dq.setZero(model.nv, model.nv);
  data.dtau_dv.setZero(model.nv, model.nv);
  data.M.setZero(model.nv, model.nv);
  for (int i = n - 1; i >= 0; --i) {
    const Joint& j = model.joints[i];
    const int nv = j.nv, iv = j.idx_v, ns = data.nv_subtree[i];
    const Matrix6& Y = data.oYcrb[i];
    const Matrix6& dY = data.doYcrb[i];
    if (j.type == JointType::Universal) {  // the second hinge of the chain first
      backward_columns(data, Y, dY, data.of[i], iv + 1, 1, ns - 1);
      backward_columns(data, Y, dY, data.of[i], iv, 1, ns);
    } else if (nv > 0) {
      backward_columns(data, Y, dY, data.of[i], iv, nv, ns);
    }
    if (j.parent >= 0) {
      data.oYcrb[j.parent] += Y;
      data.doYcrb[j.parent] += dY;
      data.of[j.parent] += data.of[i];
    }
  }
  data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose();
}

}  // namespace alexcore
