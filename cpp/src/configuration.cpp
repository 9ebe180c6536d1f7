#include <cmath>
#include <sstream>

#include "alexcore/algorithms.hpp"

namespace alexcore {

namespace {
using QuatMap = Eigen::Map<Quaternion>;
using ConstQuatMap = Eigen::Map<const Quaternion>;
// Offset of the joint's unit quaternion in q, or -1.
int quat_offset(const Joint& j) {
  if (j.type == JointType::Spherical) return j.idx_q;
  if (j.type == JointType::FreeFlyer) return j.idx_q + 3;
  return -1;
}
// exp of a rotation vector as a quaternion, w = cos(|w|/2) (Pinocchio's sign).
Quaternion quat_exp3(const Vector3& w) {
  const double th = w.norm();
  const double s = th < 1e-8 ? 0.5 - th * th / 48.0 : std::sin(0.5 * th) / th;
  return Quaternion(std::cos(0.5 * th), s * w.x(), s * w.y(), s * w.z());
}
// "q has size 20, the model needs nq = 22: joint 'canopy' (revolute) needs q[21:22]".
std::string size_message(const Model& model, const char* what, Eigen::Index size, bool config) {
  std::ostringstream m;
  m << what << " has size " << size << ", the model needs " << (config ? "nq = " : "nv = ")
    << (config ? model.nq : model.nv);
  for (const Joint& j : model.joints) {
    const int start = config ? j.idx_q : j.idx_v, n = config ? j.nq : j.nv;
    if (n > 0 && start + n > size) {
      m << ": joint '" << j.name << "' (" << joint_type_name(j.type) << ") needs " << what << "["
        << start << ":" << start + n << "]";
      return m.str();
    }
  }
  if (!model.joints.empty()) m << ": " << what << "[" << (config ? model.nq : model.nv)
                               << ":] is beyond the last joint '" << model.joints.back().name << "'";
  return m.str();
}
}  // namespace

VectorX neutral(const Model& model) {
  VectorX q = VectorX::Zero(model.nq);
  for (const Joint& j : model.joints) {
    const int k = quat_offset(j);
    if (k >= 0) q[k + 3] = 1.0;  // x y z w
  }
  return q;
}

VectorX integrate(const Model& model, const VectorX& q, const VectorX& v) {
  VectorX out = q;
  for (const Joint& j : model.joints) {
    const int iq = j.idx_q, iv = j.idx_v;
    switch (j.type) {
      case JointType::Fixed: break;
      case JointType::Revolute:
      case JointType::Prismatic:
      case JointType::Universal:
        out.segment(iq, j.nq) += v.segment(iv, j.nv);
        break;
      case JointType::Spherical: {
        const Quaternion q0 = ConstQuatMap(q.data() + iq);
        QuatMap(out.data() + iq) = (q0 * quat_exp3(v.segment<3>(iv))).normalized();
        break;
      }
      case JointType::FreeFlyer: {
        const SE3 M0(ConstQuatMap(q.data() + iq + 3).toRotationMatrix(), q.segment<3>(iq));
        const SE3 M1 = M0 * exp6(v.segment<6>(iv));
        out.segment<3>(iq) = M1.t;
        QuatMap(out.data() + iq + 3) = Quaternion(M1.R).normalized();
        // Keep the quaternion in the hemisphere of the start (as Pinocchio does).
        if (out.segment<4>(iq + 3).dot(q.segment<4>(iq + 3)) < 0) out.segment<4>(iq + 3) *= -1.0;
        break;
      }
    }
  }
  return out;
}

VectorX difference(const Model& model, const VectorX& q0, const VectorX& q1) {
  VectorX d(model.nv);
  for (const Joint& j : model.joints) {
    const int iq = j.idx_q, iv = j.idx_v;
    switch (j.type) {
      case JointType::Fixed: break;
      case JointType::Revolute:
      case JointType::Prismatic:
      case JointType::Universal:
        d.segment(iv, j.nv) = q1.segment(iq, j.nq) - q0.segment(iq, j.nq);
        break;
      case JointType::Spherical: {
        const Matrix3 R0 = ConstQuatMap(q0.data() + iq).toRotationMatrix();
        const Matrix3 R1 = ConstQuatMap(q1.data() + iq).toRotationMatrix();
        d.segment<3>(iv) = log3(R0.transpose() * R1);
        break;
      }
      case JointType::FreeFlyer: {
        const SE3 M0(ConstQuatMap(q0.data() + iq + 3).toRotationMatrix(), q0.segment<3>(iq));
        const SE3 M1(ConstQuatMap(q1.data() + iq + 3).toRotationMatrix(), q1.segment<3>(iq));
        d.segment<6>(iv) = log6(M0.inverse() * M1);
        break;
      }
    }
  }
  return d;
}

VectorX normalize(const Model& model, const VectorX& q) {
  VectorX out = q;
  for (const Joint& j : model.joints) {
    const int k = quat_offset(j);
    if (k >= 0) out.segment<4>(k).normalize();
  }
  return out;
}

void tangent_apply(const Model& model, const VectorX& q, const VectorX& w, Eigen::Ref<VectorX> qdot) {
  for (const Joint& j : model.joints) {
    const int iq = j.idx_q, iv = j.idx_v;
    const int k = quat_offset(j);
    if (k < 0) {
      qdot.segment(iq, j.nq) = w.segment(iv, j.nv);
      continue;
    }
    const int iw = (j.type == JointType::FreeFlyer) ? iv + 3 : iv;
    // d/dt [x y z w] = 1/2 quat * (omega, 0), omega in the child frame.
    const Quaternion quat = ConstQuatMap(q.data() + k);
    const Quaternion rate = quat * Quaternion(0.0, w[iw], w[iw + 1], w[iw + 2]);
    qdot.segment<4>(k) = 0.5 * rate.coeffs();
    if (j.type == JointType::FreeFlyer)  // position rate = R * v_local
      qdot.segment<3>(iq) = quat.normalized().toRotationMatrix() * w.segment<3>(iv);
  }
}

MatrixX tangent_map(const Model& model, const VectorX& q) {
  MatrixX T(model.nq, model.nv);
  VectorX e = VectorX::Zero(model.nv), col(model.nq);
  for (int c = 0; c < model.nv; ++c) {
    e[c] = 1.0;
    tangent_apply(model, q, e, col);
    T.col(c) = col;
    e[c] = 0.0;
  }
  return T;
}

void check_configuration(const Model& model, const VectorX& q, double quaternion_tolerance) {
  if (q.size() != model.nq) throw ModelError(size_message(model, "q", q.size(), true));
  for (const Joint& j : model.joints) {
    for (int i = 0; i < j.nq; ++i)
      if (!std::isfinite(q[j.idx_q + i]))
        throw ModelError("q of joint '" + j.name + "' is not finite");
    const int k = quat_offset(j);
    if (k >= 0 && std::abs(q.segment<4>(k).norm() - 1.0) > quaternion_tolerance) {
      std::ostringstream m;
      m.precision(10);
      m << "joint '" << j.name << "': quaternion [x y z w] in q[" << k << ":" << k + 4
        << "] has norm " << q.segment<4>(k).norm() << ", a unit quaternion is required";
      throw ModelError(m.str());
    }
  }
}

void check_velocity(const Model& model, const VectorX& v, const char* what) {
  if (v.size() != model.nv) throw ModelError(size_message(model, what, v.size(), false));
  for (const Joint& j : model.joints)
    for (int i = 0; i < j.nv; ++i)
      if (!std::isfinite(v[j.idx_v + i]))
        throw ModelError(std::string(what) + " of joint '" + j.name + "' is not finite");
}

void check_data(const Model& model, const Data& data) {
  bool ok = static_cast<int>(data.S.size()) == model.nbodies() && data.tau.size() == model.nv &&
            data.M.rows() == model.nv && data.ddq.size() == model.nv;
  for (int i = 0; ok && i < model.nbodies(); ++i) ok = data.Dinv[i].rows() == model.joints[i].nv;
  if (!ok) {
    std::ostringstream m;
    m << "the Data was made for another model (this one has " << model.nbodies() << " bodies, nv = "
      << model.nv << "): make it with model.create_data()";
    throw ModelError(m.str());
  }
}

}  // namespace alexcore
