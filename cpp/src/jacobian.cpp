#include "alexcore/algorithms.hpp"

namespace alexcore {

void body_jacobian(const Model& model, const Data& data, int body, ReferenceFrame frame,
                   MatrixX& J) {
  J.setZero(6, model.nv);
  const SE3 iMo = data.oMi[body].inverse();
  for_each_joint_column(model, data, body, [&](int i, const auto& col) {
    switch (frame) {
      case ReferenceFrame::World: J.col(i) = col; break;
      case ReferenceFrame::Local: J.col(i) = iMo.act_motion(col); break;
      case ReferenceFrame::LocalWorldAligned:
        J.col(i).head<3>() = col.template head<3>() - data.oMi[body].t.cross(col.template tail<3>());
        J.col(i).tail<3>() = col.template tail<3>();
        break;
    }
  });
}

void point_jacobian(const Model& model, const Data& data, int body, const Vector3& point,
                    MatrixX& J) {
  J.setZero(3, model.nv);
  const Vector3 p = data.oMi[body].act_point(point);
  for_each_joint_column(model, data, body, [&](int i, const auto& col) {
    J.col(i) = col.template head<3>() - p.cross(col.template tail<3>());
  });
}

}  // namespace alexcore
