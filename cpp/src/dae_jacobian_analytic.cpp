// The iteration matrix F_y + cj F_y' of the GGL residual (dae.hpp) from one
// linearisation:
// - the multibody rows from rnea_derivatives, with every body force (the
//   elements' and the constraint reactions) held in its body frame;
// - what those forces, the joint forces, the auxiliary rates and G v add
//   through the bodies' motions, differenced alone: the body poses,
//   velocities and accelerations are moved to first order along the
//   column from the joint motion columns and their derivatives, so that a
//   column costs the force elements and the constraint rows, not a
//   kinematics pass and an RNEA;
// - the kinematic, position-constraint and quaternion rows in closed form.
// q-columns are taken in the tangent space and mapped to q's coordinates per
// joint (docs/dae.md, "The iteration matrix").
#include <cmath>
#include <limits>

#include "alexcore/algorithms.hpp"
#include "alexcore/dae.hpp"

namespace alexcore {

DaeWorkspace::Analytic::Analytic(const System& sys) : moved(sys.model) {
  const Model& m = sys.model;
  const int n = m.nbodies();
  column_body.resize(m.nv);
  subtree_end.resize(n);
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < m.joints[i].nv; ++c) column_body[m.joints[i].idx_v + c] = i;
    int e = i + 1;  // bodies are stored depth-first: a subtree is contiguous
    for (; e < n; ++e) {
      int k = m.joints[e].parent;
      while (k > i) k = m.joints[k].parent;
      if (k != i) break;
    }
    subtree_end[i] = e;
  }
  fext_elements.assign(n, Force::Zero());
  fext_all = fext = of = fext_elements;
}

namespace {

// tau = sum over bodies of J_b^T f_b, f body forces in body frames (base kinematics in d).
void joint_torques(const Model& model, const Data& d, const std::vector<Force>& f, std::vector<Force>& of,
                   VectorX& tau) {
  const int n = model.nbodies();
  tau.resize(model.nv);
  for (int i = 0; i < n; ++i) of[i] = d.oMi[i].act_force(f[i]);
  for (int i = n - 1; i >= 0; --i) {
    const Joint& j = model.joints[i];
    tau.segment(j.idx_v, j.nv).noalias() = d.J.middleCols(j.idx_v, j.nv).transpose() * of[i];
    if (j.parent >= 0) of[j.parent] += of[i];
  }
}

// d(tangent)/d(coordinates) of a quaternion [x y z w], normalised before use: 3 x 4.
Eigen::Matrix<double, 3, 4> quaternion_tangent(const Eigen::Ref<const Eigen::Vector4d>& qc) {
  const double s = 2.0 / qc.squaredNorm();
  Eigen::Matrix<double, 3, 4> E;
  E.leftCols<3>() = s * (qc[3] * Matrix3::Identity() - skew(qc.head<3>()));
  E.col(3) = -s * qc.head<3>();
  return E;
}

Matrix3 free_joint_rotation(const VectorX& q, const Joint& j) {
  return Quaternion(q[j.idx_q + 6], q[j.idx_q + 3], q[j.idx_q + 4], q[j.idx_q + 5]).normalized().toRotationMatrix();
}

// out(:, q-coordinates) = in(:, v-coordinates) d(tangent)/d(coordinates), joint by joint.
template <class Out>
void columns_to_coordinates(const Model& model, const VectorX& q, const MatrixX& in, Out&& out) {
  for (const Joint& j : model.joints) {
    switch (j.type) {
      case JointType::Fixed:
        break;
      case JointType::Revolute:
      case JointType::Prismatic:
      case JointType::Universal:
        out.middleCols(j.idx_q, j.nq) = in.middleCols(j.idx_v, j.nv);
        break;
      case JointType::Spherical:
        out.middleCols(j.idx_q, 4).noalias() = in.middleCols(j.idx_v, 3) * quaternion_tangent(q.segment<4>(j.idx_q));
        break;
      case JointType::FreeFlyer:
        out.middleCols(j.idx_q, 3).noalias() = in.middleCols(j.idx_v, 3) * free_joint_rotation(q, j).transpose();
        out.middleCols(j.idx_q + 3, 4).noalias() =
            in.middleCols(j.idx_v + 3, 3) * quaternion_tangent(q.segment<4>(j.idx_q + 3));
        break;
    }
  }
}

// K = -d(T(q) w)/dq at fixed w, in q's coordinates, minus mu_quat on each quaternion (F_q = q' - T w - quat mu).
void kinematic_rows(const Model& model, const DaeLayout& L, const VectorX& q, const VectorX& w, const double* mu_quat,
                    MatrixX& K) {
  K.setZero(L.nq, L.nq);
  int iquat = 0;
  for (const Joint& j : model.joints) {
    if (j.type != JointType::Spherical && j.type != JointType::FreeFlyer) continue;
    const int k = j.type == JointType::FreeFlyer ? j.idx_q + 3 : j.idx_q;
    const int iw = j.type == JointType::FreeFlyer ? j.idx_v + 3 : j.idx_v;
    const Vector3 om = w.segment<3>(iw);
    // quat' = 1/2 quat * (om, 0): linear in quat.
    Eigen::Matrix4d Lq;
    Lq.topLeftCorner<3, 3>() = -skew(om);
    Lq.topRightCorner<3, 1>() = om;
    Lq.bottomLeftCorner<1, 3>() = -om.transpose();
    Lq(3, 3) = 0.0;
    K.block<4, 4>(k, k) = -0.5 * Lq - mu_quat[iquat++] * Eigen::Matrix4d::Identity();
    if (j.type == JointType::FreeFlyer)  // x' = R(quat) v: d/dtheta = -R [v]x
      K.block<3, 4>(j.idx_q, k) =
          free_joint_rotation(q, j) * skew(w.segment<3>(j.idx_v)) * quaternion_tangent(q.segment<4>(k));
  }
}

// The base point of the derivatives: kinematics of (q, v, v'), the parts that
// see the bodies' motions, rnea_derivatives, G, T and K.
void linearize(DaeWorkspace& ws, double t, const double* y, const double* yp) {
  const DaeLayout& L = ws.layout;
  const System& sys = ws.sys;
  DaeWorkspace::Analytic& A = ws.analytic;
  Data& d = ws.data;
  ws.q = Eigen::Map<const VectorX>(y, L.nq);
  ws.v = Eigen::Map<const VectorX>(y + L.iv(), L.nv);
  ws.vd = Eigen::Map<const VectorX>(yp + L.iv(), L.nv);
  const double* z = y + L.iz();
  const Eigen::Map<const VectorX> lambda(y + L.ilambda(), L.nc), mu_g(y + L.imu(), L.nc);
  effective_inputs(sys, ws.inputs, ws.p, t, z, ws.u);
  forward_kinematics(sys.model, d, ws.q, ws.v, ws.vd);
  apply_forces(sys, d, t, ws.q, ws.v, ws.u, ws.p, A.fext_elements, A.tau_elements, z);
  A.fext_all = A.fext_elements;
  A.tau_all = A.tau_elements;
  ws.zdot.resize(L.nz);
  if (L.nz > 0) aux_rates(sys, ws.inputs, d, t, ws.q, ws.v, ws.u, ws.p, z, ws.zdot.data());
  if (L.nc > 0) {
    constraint_forces(sys, d, ws.q, lambda, A.fext_all, A.tau_all);
    constraint_velocity(sys, d, ws.q, ws.v, A.gv0);
  }
  constraint_jacobian(sys, d, ws.q, ws.G);
  rnea_derivatives(sys.model, d, ws.q, ws.v, ws.vd, &A.fext_all);
  A.moved.oMi = d.oMi;
  A.moved.v = d.v;
  A.moved.a = d.a;
  A.moved_first = A.moved_end = 0;
  ws.w = ws.v;
  if (L.nc > 0) ws.w.noalias() -= ws.G.transpose() * mu_g;
  kinematic_rows(sys.model, L, ws.q, ws.w, y + L.imu() + L.nc, A.K);
  A.T = tangent_map(sys.model, ws.q);
  A.zdot.resize(L.nz);
}

// The moved bodies back at the base point.
void put_back_bodies(DaeWorkspace& ws) {
  DaeWorkspace::Analytic& A = ws.analytic;
  for (int b = A.moved_first; b < A.moved_end; ++b) {
    A.moved.oMi[b] = ws.data.oMi[b];
    A.moved.v[b] = ws.data.v[b];
    A.moved.a[b] = ws.data.a[b];
  }
  A.moved_first = A.moved_end = 0;
}

// The bodies moved by e along v-coordinate c, as a q-direction (tangent) or a
// v-direction with v' moved by cj times as much: the subtree below the column,
// in world motions: pose twist J_c; velocity dV/dq_c or J_c; acceleration
// dA/dq_c + g x J_c or dA/dv_c + cj J_c (g x J_c: rnea_derivatives' carry
// the gravity). Body frames: pose by exp(e J_c) to first order, velocity by
// Ad^-1 s1, acceleration by Ad^-1 (s2 + s1 x v_b), v_b the body's world
// velocity. The bodies moved before are put back first.
void move_along_column(DaeWorkspace& ws, int c, bool q_direction, double cj, double e) {
  const Model& model = ws.sys.model;
  const Data& d = ws.data;
  DaeWorkspace::Analytic& A = ws.analytic;
  put_back_bodies(ws);
  const int b0 = A.column_body[c];
  A.moved_first = b0;
  A.moved_end = A.subtree_end[b0];
  const Motion Jc = d.J.col(c);
  Motion s1, s2;
  if (q_direction) {
    Motion gravity = Motion::Zero();
    gravity.head<3>() = model.gravity;
    s1 = d.dVdq.col(c);
    s2 = d.dAdq.col(c) + cross_motion(gravity, Jc);
  } else {
    s1 = Jc;
    s2 = d.dAdv.col(c) + cj * Jc;
  }
  SE3 step;
  if (q_direction) {
    step.R = Matrix3::Identity() + e * skew(Jc.tail<3>());
    step.t = e * Jc.head<3>();
  }
  for (int b = b0; b < A.moved_end; ++b) {
    if (q_direction) A.moved.oMi[b] = step * d.oMi[b];
    A.moved.v[b] = d.v[b] + e * d.oMi[b].act_inv_motion(s1);
    A.moved.a[b] = d.a[b] + e * d.oMi[b].act_inv_motion(s2 + cross_motion(s1, d.ov[b]));
  }
}

// The change of the parts that see the bodies' motions, at the moved bodies and
// (qc, vc, u, zc, lambda_c when reactions), divided by e: the v rows (-J^T df -
// dtau, at the base kinematics) and the z rows (-dphi) into out.
void moved_parts(DaeWorkspace& ws, double t, double e, const VectorX& qc, const VectorX& vc,
                 const VectorX& u, const double* zc, const double* lambda_c, Eigen::Ref<VectorX> out) {
  const DaeLayout& L = ws.layout;
  const System& sys = ws.sys;
  DaeWorkspace::Analytic& A = ws.analytic;
  Data& at = A.moved;
  apply_forces(sys, at, t, qc, vc, u, ws.p, A.fext, A.tau, zc);
  if (lambda_c) constraint_forces(sys, at, qc, Eigen::Map<const VectorX>(lambda_c, L.nc), A.fext, A.tau);
  const std::vector<Force>& f0 = lambda_c ? A.fext_all : A.fext_elements;
  for (int i = 0; i < sys.model.nbodies(); ++i) A.fext[i] -= f0[i];
  A.tau -= lambda_c ? A.tau_all : A.tau_elements;
  joint_torques(sys.model, ws.data, A.fext, A.of, A.torques);
  out.head(L.nv) = -(A.torques + A.tau) / e;
  if (L.nz > 0) {
    aux_rates(sys, ws.inputs, at, t, qc, vc, u, ws.p, zc, A.zdot.data());
    out.segment(L.nv, L.nz) = -(A.zdot - ws.zdot) / e;
  }
}

}  // namespace

bool dae_jacobian_analytic(DaeWorkspace& ws, double t, double cj, double h, const double* y, const double* yp,
                           const double* ewt, double* J) {
  const DaeLayout& L = ws.layout;
  const System& sys = ws.sys;
  const Model& model = sys.model;
  const int N = L.size(), nv = L.nv, nz = L.nz, nc = L.nc;
  DaeWorkspace::Analytic& A = ws.analytic;
  Data& d = ws.data;
  Eigen::Map<MatrixX> jac(J, N, N);
  jac.setZero();
  linearize(ws, t, y, yp);
  const VectorX& q = ws.q;
  const VectorX& v = ws.v;
  const double* z = y + L.iz();
  const double* lambda = y + L.ilambda();

  // q-columns, in the tangent space first: column c moves the subtree below it rigidly by J_c.
  A.tangent.resize(nv + nz + 2 * nc, nv);
  for (int c = 0; c < nv; ++c) {
    const Joint& j = model.joints[A.column_body[c]];
    const int coord = j.idx_q + (c - j.idx_v);  // the coordinate whose weight scales the increment
    const double inc = dae_increment(y[coord], yp[coord], h, ewt[coord]);
    move_along_column(ws, c, true, cj, inc);
    A.q = q + inc * A.T.col(c);  // q moved along the column to first order
    moved_parts(ws, t, inc, A.q, v, ws.u, z, nc > 0 ? lambda : nullptr, A.tangent.col(c).head(nv + nz));
    A.tangent.col(c).head(nv) += d.dtau_dq.col(c);
    if (nc > 0) {
      constraint_velocity(sys, A.moved, A.q, v, A.gv);
      A.tangent.col(c).segment(nv + nz, nc) = (A.gv - A.gv0) / inc;
      A.tangent.col(c).segment(nv + nz + nc, nc) = ws.G.col(c);  // g's rows: dg/dtangent = G
    }
  }
  columns_to_coordinates(model, q, A.tangent, jac.block(L.iv(), 0, nv + nz + 2 * nc, L.nq));

  // v-columns, with v' moved by cj times the increment (as IDA differences them).
  for (int c = 0; c < nv; ++c) {
    const double inc = dae_increment(y[L.iv() + c], yp[L.iv() + c], h, ewt[L.iv() + c]);
    move_along_column(ws, c, false, cj, inc);
    A.v = v;
    A.v[c] += inc;
    moved_parts(ws, t, inc, q, A.v, ws.u, z, nullptr, jac.col(L.iv() + c).segment(L.iv(), nv + nz));
  }
  jac.block(L.iv(), L.iv(), nv, nv) += d.dtau_dv + cj * d.M;
  if (nc > 0) jac.block(L.ilambda(), L.iv(), nc, nv) = ws.G;
  jac.block(0, L.iv(), L.nq, nv) = -A.T;

  // z-columns: the bodies do not move.
  put_back_bodies(ws);
  A.z = Eigen::Map<const VectorX>(z, nz);
  for (int k = 0; k < nz; ++k) {
    const double inc = dae_increment(z[k], yp[L.iz() + k], h, ewt[L.iz() + k]);
    A.z[k] += inc;
    effective_inputs(sys, ws.inputs, ws.p, t, A.z.data(), A.u);
    moved_parts(ws, t, inc, q, v, A.u, A.z.data(), nullptr, jac.col(L.iz() + k).segment(L.iv(), nv + nz));
    A.z[k] = z[k];
  }
  if (nz > 0) jac.block(L.iz(), L.iz(), nz, nz).diagonal().array() += cj;

  // Kinematic and quaternion rows.
  jac.topLeftCorner(L.nq, L.nq) = A.K;
  jac.topLeftCorner(L.nq, L.nq).diagonal().array() += cj;
  for (int k = 0; k < L.nquat; ++k) {
    const int o = L.quat_offsets[k];
    jac.block(L.imu() + nc + k, o, 1, 4) = q.segment<4>(o).transpose();
  }
  dae_multiplier_columns(ws, y, ws.G, jac);
  return jac.allFinite();
}

}  // namespace alexcore
