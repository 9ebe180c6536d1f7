#include "alexcore/eigen_linear_solver.hpp"

#include <Eigen/LU>
#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "alexcore/spatial.hpp"

namespace alexcore {

namespace {
struct Content {
  Eigen::PartialPivLU<MatrixX> lu;
  int n;
};
Content* content(SUNLinearSolver S) { return static_cast<Content*>(S->content); }

SUNLinearSolver_Type get_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID get_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }

int setup(SUNLinearSolver S, SUNMatrix A) {
  Content* c = content(S);
  const Eigen::Map<const MatrixX> M(SUNDenseMatrix_Data(A), c->n, c->n);  // column-major, as SUNDIALS stores it
  c->lu.compute(M);
  // A zero pivot: singular iteration matrix; positive = recoverable, IDA cuts the step.
  const double pivot = c->lu.matrixLU().diagonal().cwiseAbs().minCoeff();
  return pivot > 0.0 && std::isfinite(pivot) ? SUNLS_SUCCESS : SUNLS_LUFACT_FAIL;
}

int solve(SUNLinearSolver S, SUNMatrix, N_Vector x, N_Vector b, sunrealtype) {
  Content* c = content(S);
  Eigen::Map<VectorX> xv(N_VGetArrayPointer(x), c->n);
  xv = c->lu.solve(Eigen::Map<const VectorX>(N_VGetArrayPointer(b), c->n));
  return SUNLS_SUCCESS;
}

int free_solver(SUNLinearSolver S) {
  delete content(S);
  S->content = nullptr;
  SUNLinSolFreeEmpty(S);
  return SUNLS_SUCCESS;
}
}  // namespace

SUNLinearSolver eigen_dense_linear_solver(SUNContext ctx, int n) {
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (!S) return nullptr;
  S->ops->gettype = get_type;
  S->ops->getid = get_id;
  S->ops->setup = setup;
  S->ops->solve = solve;
  S->ops->free = free_solver;
  S->content = new Content{Eigen::PartialPivLU<MatrixX>(n), n};
  return S;
}

}  // namespace alexcore
