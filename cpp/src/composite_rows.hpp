// The rows of the joint-space inertia matrix that one joint's columns own, in
// the world frame (Pinocchio's crba and computeRNEADerivatives share it too):
// crba and rnea_derivatives both build M this way.
#pragma once

#include "alexcore/model.hpp"

namespace alexcore {

// Columns c0 .. c0 + nc (one joint, or one hinge of a universal joint), whose
// subtree spans the ns columns from c0, with Y the subtree's composite world
// inertia: data.dFda gets Y J for these columns, and M their rows over the
// subtree, J^T of them times the subtree's Y J (filled by the joints below
// first). lazyProduct: every product has an inner dimension of 6, below where
// Eigen's blocked (packing) kernel pays off.
inline void composite_rows(Data& data, const Matrix6& Y, int c0, int nc, int ns) {
  const auto Jc = data.J.middleCols(c0, nc);
  data.dFda.middleCols(c0, nc).noalias() = Y.lazyProduct(Jc);
  data.M.block(c0, c0, nc, ns).noalias() = Jc.transpose().lazyProduct(data.dFda.middleCols(c0, ns));
}

}  // namespace alexcore
