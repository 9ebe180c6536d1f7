#include "alexcore/algorithms.hpp"

namespace alexcore {

void body_jacobian(const Model& model, const Data& data, int body, ReferenceFrame frame,
                   MatrixX& J) {
  J.setZero(6, model.nv);
  const SE3 iMo = data.oMi[body].inverse();
  for (int k = body; k >= 0; k = model.joints[k].parent) {
    const Joint& j = model.joints[k];
    for (int c = 0; c < j.nv; ++c) {
      const Motion col = data.J.col(j.idx_v + c);  // world frame, world origin
      Motion out;
      switch (frame) {
        case ReferenceFrame::World: out = col; break;
        case ReferenceFrame::Local: out = iMo.act_motion(col); break;
        case ReferenceFrame::LocalWorldAligned:
          out.head<3>() = col.head<3>() - data.oMi[body].t.cross(col.tail<3>());
          out.tail<3>() = col.tail<3>();
          break;
      }
      J.col(j.idx_v + c) = out;
    }
  }
}

void point_jacobian(const Model& model, const Data& data, int body, const Vector3& point,
                    MatrixX& J) {
  J.setZero(3, model.nv);
  const Vector3 p = data.oMi[body].act_point(point);
  for (int k = body; k >= 0; k = model.joints[k].parent) {
    const Joint& j = model.joints[k];
    for (int c = 0; c < j.nv; ++c) {
      const auto col = data.J.col(j.idx_v + c);
      J.col(j.idx_v + c) = col.head<3>() - p.cross(col.tail<3>());
    }
  }
}

}  // namespace alexcore
