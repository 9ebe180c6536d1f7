#include <functional>

#include "alexcore/equilibrium.hpp"

namespace alexcore {

// Numerical Recipes' dfridr on vectors: a tableau of central differences
// with step h0 / 1.4^k, extrapolated to h -> 0; stops when the error grows.
VectorX ridders_derivative(const std::function<VectorX(double)>& f, double h0, double& err) {
  constexpr int n = 8;
  constexpr double con = 1.4, con2 = con * con, safe = 2.0;
  std::vector<std::vector<VectorX>> a(n, std::vector<VectorX>(n));
  double h = h0;
  a[0][0] = (f(h) - f(-h)) / (2.0 * h);
  VectorX best = a[0][0];
  err = std::numeric_limits<double>::infinity();
  for (int i = 1; i < n; ++i) {
    h /= con;
    a[0][i] = (f(h) - f(-h)) / (2.0 * h);
    double fac = con2;
    for (int j = 1; j <= i; ++j) {
      a[j][i] = (a[j - 1][i] * fac - a[j - 1][i - 1]) / (fac - 1.0);
      fac *= con2;
      const double e = std::max((a[j][i] - a[j - 1][i]).cwiseAbs().maxCoeff(),
                                (a[j][i] - a[j - 1][i - 1]).cwiseAbs().maxCoeff());
      if (e <= err) {
        err = e;
        best = a[j][i];
      }
    }
    if ((a[i][i] - a[i - 1][i - 1]).cwiseAbs().maxCoeff() >= safe * err) break;
  }
  return best;
}

}  // namespace alexcore
