// The immutable description of a kinematic tree (Model) and the workspace the
// algorithms write into (Data). Joint i moves body i; its parent is a body
// index or -1 for the world. Bodies are ordered so that parents come first.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "alexcore/spatial.hpp"

namespace alexcore {

// Errors a user can cause; the bindings map them to Python exceptions.
struct ModelError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};
struct SimulationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class JointType { Fixed, Revolute, Prismatic, Universal, Spherical, FreeFlyer };

const char* joint_type_name(JointType type);
JointType joint_type_from_name(const std::string& name);

struct Joint {
  std::string name;
  JointType type = JointType::Fixed;
  int parent = -1;
  SE3 placement;                    // joint frame in the parent body's frame
  Vector3 axis = Vector3::UnitX();  // revolute, prismatic, and the first universal axis
  Vector3 axis2 = Vector3::UnitY(); // the second universal axis, in the frame after the first rotation
  int idx_q = 0, nq = 0, idx_v = 0, nv = 0;
};

struct Body {
  std::string name;
  Inertia inertia;  // in the body frame, which is the joint's child frame
};

struct Model {
  std::vector<Joint> joints;
  std::vector<Body> bodies;
  int nq = 0;
  int nv = 0;
  Vector3 gravity = Vector3(0.0, 0.0, 9.81);  // NED: gravity points down, +z

  int nbodies() const { return static_cast<int>(bodies.size()); }
  // Index of the body with this name; throws ModelError naming it if absent.
  int body_index(const std::string& name) const;
  double total_mass() const;
};

// Builds a Model, checking each body as it is added.
class ModelBuilder {
 public:
  // Adds a body moved by a joint of the given type relative to `parent`
  // (a body name, or "" / "world" for the root). Returns the body index.
  int add_body(const std::string& name, const std::string& parent, JointType type,
               const SE3& placement, const Inertia& inertia,
               const Vector3& axis = Vector3::UnitX(), const Vector3& axis2 = Vector3::UnitY());
  void set_gravity(const Vector3& g) { model_.gravity = g; }
  const Model& model() const { return model_; }
  Model build() const;

 private:
  Model model_;
};

// Checks an inertia (mass > 0, symmetric positive definite, triangle
// inequality); throws ModelError naming `who`.
void check_inertia(const Inertia& I, const std::string& who);

struct Data {
  explicit Data(const Model& model);

  std::vector<SE3> liMi;     // body frame in the parent body frame
  std::vector<SE3> oMi;      // body frame in the world
  std::vector<Matrix6x> S;   // motion subspace, body frame
  // Joint motion columns in the world frame about the world origin (6 x nv,
  // Pinocchio's data.J), from forward kinematics: Jacobians and constraint
  // rows read them instead of transforming S per row.
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;
  std::vector<Motion> v;     // spatial velocity, body frame
  std::vector<Motion> a;     // spatial acceleration, body frame (gravity not included)
  std::vector<Motion> cJ;    // velocity-product acceleration S_dot v + v x (S v), body frame
  std::vector<Force> f;      // RNEA body forces
  std::vector<Matrix6> Yc;   // ABA articulated inertias
  std::vector<Force> pA;     // ABA bias forces
  std::vector<Matrix6x> U;   // ABA: Y S
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>> Dinv;
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>> u;
  std::vector<Motion> a_gf;  // ABA: acceleration with gravity folded in

  VectorX tau;  // rnea output
  VectorX zero_v;  // nv zeros: nonlinear_effects' acceleration, without allocating
  MatrixX M;    // crba output (full symmetric); rnea_derivatives' dtau/da
  VectorX ddq;  // aba output

  // rnea_derivatives / aba_derivatives (Carpentier & Mansard 2018), in the
  // world frame and with Pinocchio's names. Bodies are stored depth-first, so
  // the v-columns of body i's subtree are idx_v .. idx_v + nv_subtree[i].
  std::vector<int> nv_subtree;
  std::vector<Motion> ov, oa_gf;         // world velocity; acceleration minus gravity
  std::vector<Force> oh, of;             // world momentum; body force (composite in the backward pass)
  std::vector<Matrix6> oYcrb, doYcrb;    // world (composite) inertia (crba too) and its variation with ov
  Eigen::Matrix<double, 6, Eigen::Dynamic> dJ, dVdq, dAdq, dAdv, dFdq, dFdv, dFda, dYtJ;  // 6 x nv
  MatrixX dtau_dq, dtau_dv;  // nv x nv, q-derivative in the tangent space (q (+) dq)
  MatrixX Minv, ddq_dq, ddq_dv;
  Eigen::LLT<MatrixX> M_llt;
};

enum class ReferenceFrame { Local, World, LocalWorldAligned };

}  // namespace alexcore
