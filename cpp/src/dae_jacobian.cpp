#include <cmath>
#include <limits>

#include "alexcore/algorithms.hpp"
#include "alexcore/dae.hpp"

namespace alexcore {

double dae_increment(double y, double yp, double h, double ewt) {
  static const double srur = std::sqrt(std::numeric_limits<double>::epsilon());
  const double inc = std::max(srur * std::max(std::abs(y), std::abs(h * yp)), 1.0 / ewt);
  return h * yp < 0 ? -inc : inc;
}

void dae_multiplier_columns(const DaeWorkspace& ws, const double* y, const MatrixX& G, Eigen::Map<MatrixX>& jac) {
  // dF_v/dlambda = -G^T,  dF_q/dmu_g = T(q) G^T,  dF_q/dmu_quat = -quat.
  const DaeLayout& L = ws.layout;
  const Eigen::Map<const VectorX> q(y, L.nq);
  if (L.nc > 0) jac.block(L.iv(), L.ilambda(), L.nv, L.nc) = -G.transpose();
  VectorX w(L.nv);
  for (int i = 0; i < L.nc; ++i) {
    w = G.row(i).transpose();
    tangent_apply(ws.sys.model, q, w, jac.col(L.imu() + i).head(L.nq));
  }
  for (int k = 0; k < L.nquat; ++k) {
    const int o = L.quat_offsets[k];
    jac.col(L.imu() + L.nc + k).segment<4>(o) = -q.segment<4>(o);
  }
}

bool dae_jacobian(DaeWorkspace& ws, double t, double cj, double h, const double* y, const double* yp,
                  const double* r, const double* ewt, double* J) {
  const DaeLayout& L = ws.layout;
  const int N = L.size();
  Eigen::Map<MatrixX> jac(J, N, N);  // column-major, as SUNDIALS' dense matrix
  jac.setZero();

  // Differential columns (q, v, z): IDA's own difference quotients, y_j and
  // y'_j moved together so that one residual gives dF/dy_j + cj dF/dy'_j.
  ws.yj = Eigen::Map<const VectorX>(y, N);
  ws.ypj = Eigen::Map<const VectorX>(yp, N);
  const Eigen::Map<const VectorX> r0(r, N);
  for (int j = 0; j < L.ilambda(); ++j) {
    const double inc = (y[j] + dae_increment(y[j], yp[j], h, ewt[j])) - y[j];
    ws.yj[j] += inc;
    ws.ypj[j] += cj * inc;
    if (!dae_residual(ws, t, ws.yj.data(), ws.ypj.data(), ws.rj.data())) return false;
    jac.col(j) = (ws.rj - r0) / inc;
    ws.yj[j] = y[j];
    ws.ypj[j] = yp[j];
  }

  if (L.nc > 0) {
    ws.q = Eigen::Map<const VectorX>(y, L.nq);
    forward_kinematics(ws.sys.model, ws.data, ws.q);
    constraint_jacobian(ws.sys, ws.data, ws.q, ws.G);
  }
  dae_multiplier_columns(ws, y, ws.G, jac);
  return jac.allFinite();
}

}  // namespace alexcore
