// A SUNDIALS dense direct linear solver backed by Eigen's partial-pivoting
// LU: SUNDIALS' own dense LU is an unvectorised loop, too slow for the ALEX
// DAE's iteration matrix (docs/dae.md).
#pragma once

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>

namespace alexcore {

SUNLinearSolver eigen_dense_linear_solver(SUNContext ctx, int n);

}  // namespace alexcore
