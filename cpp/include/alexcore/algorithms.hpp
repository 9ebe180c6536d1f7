// Rigid-body algorithms: free functions over (Model, Data), as in Pinocchio.
// Inputs are not checked here (they run in the integrator's inner loop);
// check_configuration / check_velocity do that at the API boundary.
#pragma once

#include <vector>

#include "alexcore/joint.hpp"
#include "alexcore/model.hpp"

namespace alexcore {

// configuration.cpp
VectorX neutral(const Model& model);
VectorX integrate(const Model& model, const VectorX& q, const VectorX& v);
VectorX difference(const Model& model, const VectorX& q0, const VectorX& q1);
VectorX normalize(const Model& model, const VectorX& q);
// q_dot = tangent_map(q) * v (nq x nv): quaternion kinematics for integrators.
MatrixX tangent_map(const Model& model, const VectorX& q);
void tangent_apply(const Model& model, const VectorX& q, const VectorX& w, Eigen::Ref<VectorX> qdot);
void check_configuration(const Model& model, const VectorX& q, double quaternion_tolerance = 1e-6);
void check_velocity(const Model& model, const VectorX& v, const char* what = "v");
// The Data was made for this model (Data(model)).
void check_data(const Model& model, const Data& data);

// forward_kinematics.cpp: poses; with v velocities; with a accelerations.
void forward_kinematics(const Model& model, Data& data, const VectorX& q);
void forward_kinematics(const Model& model, Data& data, const VectorX& q, const VectorX& v);
void forward_kinematics(const Model& model, Data& data, const VectorX& q, const VectorX& v,
                        const VectorX& a);

// points.cpp: body-fixed points after forward_kinematics.
Vector3 point_position(const Data& data, int body, const Vector3& point);
Vector3 point_velocity(const Data& data, int body, const Vector3& point);
// Classical acceleration of the point in the world frame (needs the accelerations).
Vector3 point_acceleration(const Data& data, int body, const Vector3& point);

// f(index in v, column of data.J) for every joint column that moves `body`
// (its chain to the root; none for the world, body -1), after forward kinematics.
template <class F>
void for_each_joint_column(const Model& model, const Data& data, int body, F&& f) {
  for (int k = body; k >= 0; k = model.joints[k].parent) {
    const Joint& j = model.joints[k];
    for (int c = 0; c < j.nv; ++c) f(j.idx_v + c, data.J.col(j.idx_v + c));
  }
}

// jacobian.cpp (after forward_kinematics with q).
void body_jacobian(const Model& model, const Data& data, int body, ReferenceFrame frame,
                   MatrixX& J);
// World-frame linear-velocity Jacobian (3 x nv) of a body-fixed point.
void point_jacobian(const Model& model, const Data& data, int body, const Vector3& point,
                    MatrixX& J);

// rnea.cpp: tau = M(q) a + h(q, v) - sum J^T fext, fext per body in the body frame.
const VectorX& rnea(const Model& model, Data& data, const VectorX& q, const VectorX& v,
                    const VectorX& a, const std::vector<Force>* fext = nullptr);
// The same, after forward_kinematics(q, v) is in data (the DAE residual has it already).
const VectorX& rnea_from_kinematics(const Model& model, Data& data, const VectorX& q, const VectorX& v,
                                    const VectorX& a, const std::vector<Force>* fext = nullptr);
const VectorX& nonlinear_effects(const Model& model, Data& data, const VectorX& q,
                                 const VectorX& v);
// crba.cpp: joint-space mass matrix, both triangles filled.
const MatrixX& crba(const Model& model, Data& data, const VectorX& q);
// aba.cpp: forward dynamics.
const VectorX& aba(const Model& model, Data& data, const VectorX& q, const VectorX& v,
                   const VectorX& tau, const std::vector<Force>* fext = nullptr);

// rnea_derivatives.cpp: the partial derivatives of rnea at (q, v, a[, fext]),
// fext held fixed in the body frames: data.dtau_dq, data.dtau_dv and
// data.M = dtau/da (both triangles); data.tau = rnea. The q-derivative is
// taken in the tangent space, d tau(integrate(q, dq)) / d dq at dq = 0, as
// Pinocchio's computeRNEADerivatives.
void rnea_derivatives(const Model& model, Data& data, const VectorX& q, const VectorX& v, const VectorX& a,
                      const std::vector<Force>* fext = nullptr);
// aba_derivatives.cpp: the partial derivatives of aba at (q, v, tau[, fext]):
// data.ddq_dq, data.ddq_dv and data.Minv = dddq/dtau; data.ddq = aba.
void aba_derivatives(const Model& model, Data& data, const VectorX& q, const VectorX& v, const VectorX& tau,
                     const std::vector<Force>* fext = nullptr);

// energy.cpp
double kinetic_energy(const Model& model, Data& data, const VectorX& q, const VectorX& v);
double potential_energy(const Model& model, Data& data, const VectorX& q);
// Total linear and angular momentum about the world origin, world frame [p; L].
Vector6 momentum(const Model& model, Data& data, const VectorX& q, const VectorX& v);

}  // namespace alexcore
