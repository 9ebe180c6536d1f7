// Derivatives of forward dynamics from those of inverse dynamics: with
// ddq = aba(q, v, tau), rnea(q, v, ddq) = tau holds identically, so
// dddq/dq = -M^-1 dtau/dq and dddq/dv = -M^-1 dtau/dv at a = ddq, and
// dddq/dtau = M^-1 (Carpentier & Mansard 2018, section IV).
#include "alexcore/algorithms.hpp"

namespace alexcore {

void aba_derivatives(const Model& model, Data& data, const VectorX& q, const VectorX& v, const VectorX& tau,
                     const std::vector<Force>* fext) {
  aba(model, data, q, v, tau, fext);
  rnea_derivatives(model, data, q, v, data.ddq, fext);
  data.M_llt.compute(data.M);
  data.Minv.setIdentity(model.nv, model.nv);
  data.M_llt.solveInPlace(data.Minv);
  data.ddq_dq.noalias() = -data.Minv * data.dtau_dq;
  data.ddq_dv.noalias() = -data.Minv * data.dtau_dv;
}

}  // namespace alexcore
