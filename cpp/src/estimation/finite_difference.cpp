#include <algorithm>
#include <cmath>

#include "alexcore/estimation/estimator.hpp"
#include "alexcore/parallel.hpp"

namespace alexcore {

namespace {
// One Jacobian column: forward (or backward near an upper bound / when the
// forward trial fails) or central differences.
bool difference_column(ResidualModel& model, const VectorX& theta, const VectorX& r0, int j,
                       double h, const EstimatorOptions& options, MatrixX& J) {
  const bool room_up = options.upper.size() == 0 || theta[j] + h <= options.upper[j];
  const bool room_down = options.lower.size() == 0 || theta[j] - h >= options.lower[j];
  VectorX th = theta, rp, rm;
  bool up = false, down = false;
  if (room_up) {
    th[j] = theta[j] + h;
    up = model.residuals(th, rp);
  }
  const bool central = options.finite_difference == FiniteDifference::Central;
  if (room_down && (central || !up)) {
    th[j] = theta[j] - h;
    down = model.residuals(th, rm);
  }
  if (up && down) J.col(j) = (rp - rm) / (2.0 * h);
  else if (up) J.col(j) = (rp - r0) / h;
  else if (down) J.col(j) = (r0 - rm) / h;
  return up || down;
}
}  // namespace

bool residual_jacobian(ResidualModel& model, std::vector<std::unique_ptr<ResidualModel>>& clones,
                       const VectorX& theta, const VectorX& r0, const EstimatorOptions& options,
                       const VectorX& scale, MatrixX& J) {
  const int n = static_cast<int>(theta.size());
  J.resize(r0.size(), n);
  const double rel = options.fd_step > 0.0 ? options.fd_step
                     : options.finite_difference == FiniteDifference::Central ? 1e-4 : 1e-6;
  std::vector<ResidualModel*> workers{&model};
  for (auto& c : clones) workers.push_back(c.get());
  const int nw = std::min<int>(static_cast<int>(workers.size()), std::max(n, 1));
  std::vector<char> ok(n, 0);
  parallel_for(nw, [&](int w) {
    for (int j = w; j < n; j += nw) {
      const double h = rel * std::max(std::abs(theta[j]), scale[j]);
      ok[j] = difference_column(*workers[w], theta, r0, j, h, options, J);
    }
  });
  return std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
}

}  // namespace alexcore
