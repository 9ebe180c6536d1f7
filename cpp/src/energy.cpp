#include "alexcore/algorithms.hpp"

namespace alexcore {

double kinetic_energy(const Model& model, Data& data, const VectorX& q, const VectorX& v) {
  forward_kinematics(model, data, q, v);
  double T = 0.0;
  for (int i = 0; i < model.nbodies(); ++i) T += model.bodies[i].inertia.kinetic_energy(data.v[i]);
  return T;
}

double potential_energy(const Model& model, Data& data, const VectorX& q) {
  forward_kinematics(model, data, q);
  double U = 0.0;
  for (int i = 0; i < model.nbodies(); ++i) {
    const Inertia& I = model.bodies[i].inertia;
    U -= I.mass * model.gravity.dot(data.oMi[i].act_point(I.com));
  }
  return U;
}

Vector6 momentum(const Model& model, Data& data, const VectorX& q, const VectorX& v) {
  forward_kinematics(model, data, q, v);
  Vector6 h = Vector6::Zero();
  for (int i = 0; i < model.nbodies(); ++i)
    h += data.oMi[i].act_force(model.bodies[i].inertia * data.v[i]);
  return h;
}

}  // namespace alexcore
