#include "alexcore/algorithms.hpp"
#include "alexcore/system.hpp"

namespace alexcore {

namespace {
Vector3 world_point(const Data& d, int body, const Vector3& p) {
  return body < 0 ? p : d.oMi[body].act_point(p);
}
Vector3 world_dir(const Data& d, int body, const Vector3& a) {
  return body < 0 ? a : Vector3(d.oMi[body].R * a);
}
Vector3 world_point_velocity(const Data& d, int body, const Vector3& p) {
  return body < 0 ? Vector3::Zero() : point_velocity(d, body, p);
}
Vector3 world_point_bias_acc(const Data& d, int body, const Vector3& p) {
  return body < 0 ? Vector3::Zero() : point_acceleration(d, body, p);
}
Vector3 world_omega(const Data& d, int body) {
  return body < 0 ? Vector3::Zero() : Vector3(d.oMi[body].R * d.v[body].tail<3>());
}
Vector3 world_alpha(const Data& d, int body) {
  return body < 0 ? Vector3::Zero() : Vector3(d.oMi[body].R * d.a[body].tail<3>());
}

// G_row += r . (linear velocity of world point p) + s . (angular velocity), both of `body`.
void add_row(const Model& model, const Data& d, int body, const Vector3& p, const Vector3& r,
             const Vector3& s, MatrixX& G, int row) {
  const Vector3 s_total = s + p.cross(r);
  for_each_joint_column(model, d, body, [&](int i, const auto& col) {
    G(row, i) += r.dot(col.template head<3>()) + s_total.dot(col.template tail<3>());
  });
}
// G_rows += sign * (linear velocity of world point p of `body`): three rows at once.
void add_point_rows(const Model& model, const Data& d, int body, const Vector3& p, double sign, MatrixX& G,
                    int row) {
  for_each_joint_column(model, d, body, [&](int i, const auto& col) {
    G.block<3, 1>(row, i) += sign * (col.template head<3>() - p.cross(col.template tail<3>()));
  });
}
}  // namespace

void constraint_residual(const System& sys, const Data& d, const VectorX& q, VectorX& g) {
  g.resize(sys.n_constraint_rows());
  int row = 0;
  for (const Constraint& c : sys.constraints) {
    if (c.user) {  // users see unit quaternions, whatever the integrator's trial step
      g.segment(row, c.user->rows) = c.user->g(normalize(sys.model, q));
      row += c.user->rows;
      continue;
    }
    for (const Primitive& pr : c.parts) {
      switch (pr.type) {
        case PrimitiveType::Coincident:
          g.segment<3>(row) = world_point(d, pr.body_a, pr.a) - world_point(d, pr.body_b, pr.b);
          break;
        case PrimitiveType::Distance: {
          const Vector3 dd = world_point(d, pr.body_a, pr.a) - world_point(d, pr.body_b, pr.b);
          g[row] = 0.5 * (dd.squaredNorm() - pr.length * pr.length);
          break;
        }
        case PrimitiveType::Perpendicular:
          g[row] = world_dir(d, pr.body_a, pr.a).dot(world_dir(d, pr.body_b, pr.b));
          break;
      }
      row += pr.rows();
    }
  }
}

void constraint_jacobian(const System& sys, const Data& d, const VectorX& q, MatrixX& G) {
  const Model& model = sys.model;
  G.setZero(sys.n_constraint_rows(), model.nv);
  int row = 0;
  const Vector3 zero = Vector3::Zero();
  for (const Constraint& c : sys.constraints) {
    if (c.user) {
      G.middleRows(row, c.user->rows) = c.user->G(normalize(sys.model, q));
      row += c.user->rows;
      continue;
    }
    for (const Primitive& pr : c.parts) {
      const Vector3 pa = world_point(d, pr.body_a, pr.a), pb = world_point(d, pr.body_b, pr.b);
      switch (pr.type) {
        case PrimitiveType::Coincident:
          add_point_rows(model, d, pr.body_a, pa, 1.0, G, row);
          add_point_rows(model, d, pr.body_b, pb, -1.0, G, row);
          break;
        case PrimitiveType::Distance:
          add_row(model, d, pr.body_a, pa, pa - pb, zero, G, row);
          add_row(model, d, pr.body_b, pb, pb - pa, zero, G, row);
          break;
        case PrimitiveType::Perpendicular: {
          const Vector3 n = world_dir(d, pr.body_a, pr.a).cross(world_dir(d, pr.body_b, pr.b));
          add_row(model, d, pr.body_a, zero, zero, n, G, row);
          add_row(model, d, pr.body_b, zero, zero, -n, G, row);
          break;
        }
      }
      row += pr.rows();
    }
  }
}

void constraint_bias(const System& sys, const Data& d, const VectorX& q, const VectorX& v,
                     VectorX& gamma) {
  gamma.resize(sys.n_constraint_rows());
  int row = 0;
  for (const Constraint& c : sys.constraints) {
    if (c.user) {
      // Slow path: d/dt (G v) at fixed v by a central difference along the motion.
      const double h = 1e-6 / std::max(1.0, v.norm());
      const VectorX qp = integrate(sys.model, q, h * v), qm = integrate(sys.model, q, -h * v);
      gamma.segment(row, c.user->rows) =
          (c.user->G(normalize(sys.model, qp)) * v - c.user->G(normalize(sys.model, qm)) * v) / (2.0 * h);
      row += c.user->rows;
      continue;
    }
    for (const Primitive& pr : c.parts) {
      switch (pr.type) {
        case PrimitiveType::Coincident:
          gamma.segment<3>(row) =
              world_point_bias_acc(d, pr.body_a, pr.a) - world_point_bias_acc(d, pr.body_b, pr.b);
          break;
        case PrimitiveType::Distance: {
          const Vector3 dd = world_point(d, pr.body_a, pr.a) - world_point(d, pr.body_b, pr.b);
          const Vector3 dv = world_point_velocity(d, pr.body_a, pr.a) - world_point_velocity(d, pr.body_b, pr.b);
          const Vector3 da = world_point_bias_acc(d, pr.body_a, pr.a) - world_point_bias_acc(d, pr.body_b, pr.b);
          gamma[row] = dv.squaredNorm() + dd.dot(da);
          break;
        }
        case PrimitiveType::Perpendicular: {
          const Vector3 u = world_dir(d, pr.body_a, pr.a), w = world_dir(d, pr.body_b, pr.b);
          const Vector3 wa = world_omega(d, pr.body_a), wb = world_omega(d, pr.body_b);
          const Vector3 ud = wa.cross(u), wd = wb.cross(w);
          const Vector3 udd = world_alpha(d, pr.body_a).cross(u) + wa.cross(ud);
          const Vector3 wdd = world_alpha(d, pr.body_b).cross(w) + wb.cross(wd);
          gamma[row] = udd.dot(w) + 2.0 * ud.dot(wd) + u.dot(wdd);
          break;
        }
      }
      row += pr.rows();
    }
  }
}

void constraint_velocity(const System& sys, const Data& d, const VectorX& q, const VectorX& v, VectorX& gv) {
  gv.resize(sys.n_constraint_rows());
  int row = 0;
  for (const Constraint& c : sys.constraints) {
    if (c.user) {
      gv.segment(row, c.user->rows) = c.user->G(normalize(sys.model, q)) * v;
      row += c.user->rows;
      continue;
    }
    for (const Primitive& pr : c.parts) {
      const Vector3 dv = world_point_velocity(d, pr.body_a, pr.a) - world_point_velocity(d, pr.body_b, pr.b);
      switch (pr.type) {
        case PrimitiveType::Coincident:
          gv.segment<3>(row) = dv;
          break;
        case PrimitiveType::Distance:
          gv[row] = (world_point(d, pr.body_a, pr.a) - world_point(d, pr.body_b, pr.b)).dot(dv);
          break;
        case PrimitiveType::Perpendicular: {
          const Vector3 u = world_dir(d, pr.body_a, pr.a), w = world_dir(d, pr.body_b, pr.b);
          gv[row] = world_omega(d, pr.body_a).cross(u).dot(w) + u.dot(world_omega(d, pr.body_b).cross(w));
          break;
        }
      }
      row += pr.rows();
    }
  }
}

void constraint_forces(const System& sys, const Data& d, const VectorX& q, const Eigen::Ref<const VectorX>& lambda,
                       std::vector<Force>& fext, VectorX& tau) {
  int row = 0;
  const auto add_moment = [&](int body, const Vector3& m_world) {
    if (body >= 0) fext[body].tail<3>() += d.oMi[body].R.transpose() * m_world;
  };
  for (const Constraint& c : sys.constraints) {
    if (c.user) {
      tau.noalias() += c.user->G(normalize(sys.model, q)).transpose() * lambda.segment(row, c.user->rows);
      row += c.user->rows;
      continue;
    }
    for (const Primitive& pr : c.parts) {
      switch (pr.type) {
        case PrimitiveType::Coincident: {
          const Vector3 f = lambda.segment<3>(row);
          add_point_force(d, pr.body_a, pr.a, f, fext);
          add_point_force(d, pr.body_b, pr.b, -f, fext);
          break;
        }
        case PrimitiveType::Distance: {
          const Vector3 f = lambda[row] * (world_point(d, pr.body_a, pr.a) - world_point(d, pr.body_b, pr.b));
          add_point_force(d, pr.body_a, pr.a, f, fext);
          add_point_force(d, pr.body_b, pr.b, -f, fext);
          break;
        }
        case PrimitiveType::Perpendicular: {
          const Vector3 m = lambda[row] * world_dir(d, pr.body_a, pr.a).cross(world_dir(d, pr.body_b, pr.b));
          add_moment(pr.body_a, m);
          add_moment(pr.body_b, -m);
          break;
        }
      }
      row += pr.rows();
    }
  }
}

}  // namespace alexcore
