#include <cmath>
#include <sstream>

#include "alexcore/algorithms.hpp"
#include "alexcore/dae.hpp"

namespace alexcore {

DaeLayout::DaeLayout(const System& sys)
    : nq(sys.model.nq), nv(sys.model.nv), nz(sys.n_aux()), nc(sys.n_constraint_rows()), nquat(0) {
  for (const Joint& j : sys.model.joints) {
    if (j.type == JointType::Spherical) quat_offsets.push_back(j.idx_q);
    if (j.type == JointType::FreeFlyer) quat_offsets.push_back(j.idx_q + 3);
  }
  nquat = static_cast<int>(quat_offsets.size());
}

DaeWorkspace::DaeWorkspace(const System& s, const VectorX& params, const InputTable& in)
    : sys(s), p(params), inputs(in), layout(s), data(s.model), fext(s.model.nbodies(), Force::Zero()), analytic(s) {
  const int nq = layout.nq, nv = layout.nv;
  tau_f.setZero(nv);
  q.setZero(nq);
  v.setZero(nv);
  qd.setZero(nq);
  vd.setZero(nv);
  w.setZero(nv);
  G.setZero(layout.nc, nv);
  zdot.setZero(layout.nz);
  yj.setZero(layout.size());
  ypj.setZero(layout.size());
  rj.setZero(layout.size());
}

bool dae_sensitivity_residual(DaeWorkspace& ws, double t, const double* y, const double* yp, const double* r,
                              const std::vector<int>& parameters, const std::vector<double>& eps,
                              const double* const* yS, const double* const* ypS, double* const* rS) {
  const int N = ws.layout.size();
  const Eigen::Map<const VectorX> y0(y, N), yp0(yp, N), r0(r, N);
  for (size_t k = 0; k < parameters.size(); ++k) {
    const int i = parameters[k];
    const double e = eps[k], p_i = ws.p[i];
    ws.yj = y0 + e * Eigen::Map<const VectorX>(yS[k], N);
    ws.ypj = yp0 + e * Eigen::Map<const VectorX>(ypS[k], N);
    ws.p[i] = p_i + e;
    const bool ok = dae_residual(ws, t, ws.yj.data(), ws.ypj.data(), ws.rj.data());
    ws.p[i] = p_i;
    if (!ok) return false;
    Eigen::Map<VectorX>(rS[k], N) = (ws.rj - r0) / e;
  }
  return true;
}

bool dae_residual(DaeWorkspace& ws, double t, const double* y, const double* yp, double* r) {
  const DaeLayout& L = ws.layout;
  const Model& model = ws.sys.model;
  ++ws.evals;
  ws.q = Eigen::Map<const VectorX>(y, L.nq);
  ws.v = Eigen::Map<const VectorX>(y + L.iv(), L.nv);
  ws.vd = Eigen::Map<const VectorX>(yp + L.iv(), L.nv);
  const Eigen::Map<const VectorX> lambda(y + L.ilambda(), L.nc);
  const Eigen::Map<const VectorX> mu_g(y + L.imu(), L.nc);
  Eigen::Map<VectorX> res(r, L.size());

  const double* z = y + L.iz();
  effective_inputs(ws.sys, ws.inputs, ws.p, t, z, ws.u);
  forward_kinematics(model, ws.data, ws.q, ws.v);
  apply_forces(ws.sys, ws.data, t, ws.q, ws.v, ws.u, ws.p, ws.fext, ws.tau_f, z);
  const VectorX& tau = rnea_from_kinematics(model, ws.data, ws.q, ws.v, ws.vd, &ws.fext);
  if (L.nz > 0) {  // filters may use the accelerations now in data
    aux_rates(ws.sys, ws.inputs, ws.data, t, ws.q, ws.v, ws.u, ws.p, z, ws.zdot.data());
    res.segment(L.iz(), L.nz) = Eigen::Map<const VectorX>(yp + L.iz(), L.nz) - ws.zdot;
  }
  constraint_residual(ws.sys, ws.data, ws.q, ws.g);
  constraint_jacobian(ws.sys, ws.data, ws.q, ws.G);

  // Kinematics with the GGL projection term.
  // lazyProduct: these products are a few dozen entries, below where Eigen's
  // blocked matrix-vector kernel pays off.
  ws.w = ws.v;
  if (L.nc > 0) ws.w.noalias() -= ws.G.transpose().lazyProduct(mu_g);
  tangent_apply(model, ws.q, ws.w, ws.qd);
  res.head(L.nq) = Eigen::Map<const VectorX>(yp, L.nq) - ws.qd;
  for (int k = 0; k < L.nquat; ++k) {
    const int o = L.quat_offsets[k];
    res.segment<4>(o) -= ws.q.segment<4>(o) * y[L.imu() + L.nc + k];
  }
  res.segment(L.iv(), L.nv) = tau - ws.tau_f;
  if (L.nc > 0) {
    res.segment(L.iv(), L.nv).noalias() -= ws.G.transpose().lazyProduct(lambda);
    res.segment(L.ilambda(), L.nc).noalias() = ws.G.lazyProduct(ws.v);
    res.segment(L.imu(), L.nc) = ws.g;
  }
  for (int k = 0; k < L.nquat; ++k)
    res[L.imu() + L.nc + k] = 0.5 * (ws.q.segment<4>(L.quat_offsets[k]).squaredNorm() - 1.0);
  return res.allFinite();
}

void constraint_drift(const System& sys, const VectorX& g, double& metres, double& radians) {
  metres = radians = 0.0;
  int row = 0;
  for (const Constraint& c : sys.constraints) {
    if (c.user) {  // a user's rows: taken as lengths
      metres = std::max(metres, g.segment(row, c.user->rows).cwiseAbs().maxCoeff());
      row += c.user->rows;
      continue;
    }
    for (const Primitive& pr : c.parts) {
      switch (pr.type) {
        case PrimitiveType::Coincident:
          metres = std::max(metres, g.segment<3>(row).cwiseAbs().maxCoeff());
          break;
        case PrimitiveType::Distance:  // g = (d^2 - L^2)/2 ~ L (d - L)
          metres = std::max(metres, std::abs(std::sqrt(std::max(0.0, 2.0 * g[row] + pr.length * pr.length)) - pr.length));
          break;
        case PrimitiveType::Perpendicular:
          radians = std::max(radians, std::abs(g[row]));
          break;
      }
      row += pr.rows();
    }
  }
}

std::string dae_variable_name(const System& sys, const DaeLayout& L, int i) {
  std::ostringstream out;
  if (i < L.ilambda()) {
    const bool in_v = i >= L.iv();
    for (const Joint& j : sys.model.joints) {
      const int start = in_v ? L.iv() + j.idx_v : j.idx_q, n = in_v ? j.nv : j.nq;
      if (i < L.iz() && i >= start && i < start + n) {
        out << (in_v ? "v[" : "q[") << i - start << "] of joint '" << j.name << "'";
        return out.str();
      }
    }
    int k = i - L.iz();
    if (sys.actuator && k < sys.actuator->n_aux()) {
      out << "actuator state " << k;
      return out.str();
    }
    k -= sys.actuator ? sys.actuator->n_aux() : 0;
    for (const auto& e : sys.forces) {
      if (k < e->n_aux()) {
        out << "auxiliary state " << k << " of force element '" << e->name << "'";
        return out.str();
      }
      k -= e->n_aux();
    }
  } else if (i < L.imu() + L.nc) {
    const bool mu = i >= L.imu();
    out << (mu ? "mu" : "lambda") << " of constraint '"
        << constraint_row_name(sys, i - (mu ? L.imu() : L.ilambda())) << "'";
    return out.str();
  }
  out << "quaternion multiplier " << i - L.imu() - L.nc;
  return out.str();
}

}  // namespace alexcore
