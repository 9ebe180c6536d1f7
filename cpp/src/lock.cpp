#include "alexcore/algorithms.hpp"
#include "alexcore/system.hpp"

namespace alexcore {

System lock_relative_motion(const System& sys, const VectorX& q_ref) {
  const Model& m = sys.model;
  check_configuration(m, q_ref);
  ModelBuilder b;
  b.set_gravity(m.gravity);
  for (int i = 0; i < m.nbodies(); ++i) {
    const Joint& j = m.joints[i];
    const std::string parent = j.parent < 0 ? "world" : m.bodies[j.parent].name;
    if (j.parent < 0) {
      b.add_body(j.name, parent, j.type, j.placement, m.bodies[i].inertia, j.axis, j.axis2);
      continue;
    }
    SE3 MJ;
    Matrix6x S;
    joint_calc(j, q_ref, MJ, S);
    b.add_body(j.name, parent, JointType::Fixed, j.placement * MJ, m.bodies[i].inertia);
  }
  System out;
  out.model = b.build();
  out.parameters = sys.parameters;
  out.input_names = sys.input_names;
  out.actuator = sys.actuator;  // the strokes' lag and play act outside the locked joints
  for (const auto& f : sys.forces)
    if (!dynamic_cast<const JointSpringDamper*>(f.get())) out.forces.push_back(f);
  return out;
}

VectorX locked_configuration(const System& full, const System& locked, const VectorX& q) {
  VectorX out = neutral(locked.model);
  for (int i = 0; i < locked.model.nbodies(); ++i) {
    const Joint& jl = locked.model.joints[i];
    if (jl.nq > 0) out.segment(jl.idx_q, jl.nq) = q.segment(full.model.joints[i].idx_q, jl.nq);
  }
  return out;
}

}  // namespace alexcore
