#include <cmath>
#include <limits>

#include <Eigen/SVD>

#include "alexcore/estimation/statistics.hpp"

namespace alexcore {

CramerRao cramer_rao(const MatrixX& J, double rank_tolerance, double correlation_threshold) {
  const int n = static_cast<int>(J.cols());
  CramerRao cr;
  // Column normalisation makes the rank test independent of the parameters' units.
  VectorX d = J.colwise().norm().transpose();
  VectorX dinv = VectorX::Zero(n);
  for (int i = 0; i < n; ++i)
    if (d[i] > 0.0 && std::isfinite(d[i])) dinv[i] = 1.0 / d[i];
  const MatrixX Jn = J * dinv.asDiagonal();
  Eigen::BDCSVD<MatrixX> svd(Jn, Eigen::ComputeThinV);
  cr.singular_values = svd.singularValues();
  const double smax = cr.singular_values.size() ? cr.singular_values[0] : 0.0;
  cr.rank = 0;
  for (int i = 0; i < cr.singular_values.size(); ++i)
    if (cr.singular_values[i] > rank_tolerance * smax && smax > 0.0) ++cr.rank;
  cr.rank_deficient = cr.rank < n;

  const MatrixX& V = svd.matrixV();
  VectorX s_inv2 = VectorX::Zero(n);
  for (int i = 0; i < cr.rank; ++i) s_inv2[i] = 1.0 / (cr.singular_values[i] * cr.singular_values[i]);
  // Pseudo-inverse of the (normalised) information matrix, scaled back.
  const MatrixX covn = V * s_inv2.asDiagonal() * V.transpose();
  cr.covariance = dinv.asDiagonal() * covn * dinv.asDiagonal();

  // A parameter with a share in the null space is not determined by the data.
  std::vector<bool> in_null(n, false);
  for (int i = 0; i < n; ++i) {
    if (dinv[i] == 0.0) in_null[i] = true;  // the outputs do not depend on it at all
    for (int k = cr.rank; k < n; ++k)
      if (std::abs(V(i, k)) > 0.05) in_null[i] = true;
  }
  cr.directions = V;
  cr.inflation = covn.diagonal().cwiseMax(0.0).cwiseSqrt();
  cr.std.resize(n);
  for (int i = 0; i < n; ++i) {
    if (in_null[i]) cr.unidentifiable.push_back(i);
    cr.std[i] = in_null[i] ? std::numeric_limits<double>::infinity()
                           : std::sqrt(std::max(cr.covariance(i, i), 0.0));
  }
  cr.correlation = MatrixX::Identity(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      const double den = std::sqrt(std::max(covn(i, i), 0.0) * std::max(covn(j, j), 0.0));
      cr.correlation(i, j) = den > 0.0 ? covn(i, j) / den : 0.0;
    }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (std::abs(cr.correlation(i, j)) > correlation_threshold)
        cr.highly_correlated.push_back({i, j, cr.correlation(i, j)});
  return cr;
}

}  // namespace alexcore
