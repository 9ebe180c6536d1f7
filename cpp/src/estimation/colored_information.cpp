#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include <unsupported/Eigen/FFT>

#include "alexcore/estimation/statistics.hpp"
#include "alexcore/model.hpp"

namespace alexcore {

namespace {
using Complex = std::complex<double>;
using Spectrum = std::vector<Complex>;
// An autocorrelation below this fraction of the variance counts as decorrelated.
constexpr double kDecorrelated = 0.05;

// The middle term of one record, rows [first, first + L) of G and E.
void add_record(const std::vector<MatrixX>& G, const MatrixX& E, const std::vector<int>& used, int first,
                int L, int max_lag, MatrixX& B) {
  const int np = static_cast<int>(G.front().cols());
  const int nc = static_cast<int>(used.size());
  int n = 1;
  while (n < 2 * L) n *= 2;  // zero padding: the circular correlations are the linear ones
  Eigen::FFT<double> fft;
  auto transform = [&](auto value) {
    Spectrum x(n, Complex(0.0)), X;
    for (int k = 0; k < L; ++k) x[k] = value(k);
    fft.fwd(X, x);
    return X;
  };
  std::vector<Spectrum> e_hat(nc), mask_hat(nc);
  for (int a = 0; a < nc; ++a) {
    const int c = used[a];
    e_hat[a] = transform([&](int k) { const double e = E(first + k, c); return std::isfinite(e) ? e : 0.0; });
    mask_hat[a] = transform([&](int k) { return std::isfinite(E(first + k, c)) ? 1.0 : 0.0; });
  }
  // Unbiased correlations r_ab(m) = E[e_a(k) e_b(k + m)], circularly at index m mod n.
  std::vector<std::vector<double>> r(nc * nc, std::vector<double>(n, 0.0));
  Spectrum product(n), sums, counts;
  for (int a = 0; a < nc; ++a)
    for (int b = 0; b < nc; ++b) {
      for (int f = 0; f < n; ++f) product[f] = std::conj(e_hat[a][f]) * e_hat[b][f];
      fft.inv(sums, product);
      for (int f = 0; f < n; ++f) product[f] = std::conj(mask_hat[a][f]) * mask_hat[b][f];
      fft.inv(counts, product);
      for (int m = -(L - 1); m < L; ++m) {
        const int i = m >= 0 ? m : n + m;
        const double pairs = std::round(counts[i].real());
        if (pairs >= 1.0) r[a * nc + b][i] = sums[i].real() / pairs;
      }
    }
  int lags = L - 1;
  if (max_lag > 0) lags = std::min(max_lag, L - 1);
  if (max_lag < 0) {
    // Twice the longest decorrelation lag of the channels' autocorrelations, at most a tenth of the record.
    int longest = 1;
    for (int a = 0; a < nc; ++a) {
      const std::vector<double>& raa = r[a * nc + a];
      int m = 1;
      while (m < L - 1 && raa[0] > 0.0 && std::abs(raa[m]) >= kDecorrelated * raa[0]) ++m;
      longest = std::max(longest, m);
    }
    lags = std::max(1, std::min(2 * longest, L / 10));
  }
  // R_hat[a * nc + b](f): the DFT of r_ab over |m| <= lags; Bartlett weights when truncated.
  std::vector<Spectrum> R_hat(nc * nc);
  Spectrum w(n);
  for (int ab = 0; ab < nc * nc; ++ab) {
    std::fill(w.begin(), w.end(), Complex(0.0));
    for (int m = -lags; m <= lags; ++m) {
      const int i = m >= 0 ? m : n + m;
      w[i] = r[ab][i] * (max_lag == 0 ? 1.0 : 1.0 - std::abs(m) / (lags + 1.0));
    }
    fft.fwd(R_hat[ab], w);
  }
  std::vector<Spectrum> G_hat(nc * np);
  for (int a = 0; a < nc; ++a)
    for (int p = 0; p < np; ++p) G_hat[a * np + p] = transform([&](int k) { return G[used[a]](first + k, p); });
  // B += 1/n sum_f Re[G_hat(f)^T R_hat(f) conj(G_hat(f))] (Parseval).
  Eigen::MatrixXcd Gf(nc, np), Rf(nc, nc), T(nc, np);
  MatrixX sum = MatrixX::Zero(np, np);
  for (int f = 0; f < n; ++f) {
    for (int a = 0; a < nc; ++a) {
      for (int p = 0; p < np; ++p) Gf(a, p) = G_hat[a * np + p][f];
      for (int b = 0; b < nc; ++b) Rf(a, b) = R_hat[a * nc + b][f];
    }
    T.noalias() = Rf * Gf.conjugate();
    sum.noalias() += (Gf.transpose() * T).real();
  }
  B += (sum + sum.transpose()) / (2.0 * n);
}
}  // namespace

MatrixX colored_information(const std::vector<MatrixX>& G, const MatrixX& E, const std::vector<int>& record_starts,
                            int max_lag) {
  if (G.empty()) throw ModelError("colored_information: no channels");
  const int N = static_cast<int>(E.rows()), np = static_cast<int>(G.front().cols());
  if (static_cast<int>(G.size()) != E.cols())
    throw ModelError("colored_information: " + std::to_string(G.size()) + " sensitivity matrices for " +
                     std::to_string(E.cols()) + " residual channels");
  for (const MatrixX& g : G)
    if (g.rows() != N || g.cols() != np)
      throw ModelError("colored_information: every channel's sensitivities must be " + std::to_string(N) + " x " +
                       std::to_string(np));
  // Channels without sensitivity (not fitted) add nothing: skip their correlations.
  std::vector<int> used;
  for (int c = 0; c < E.cols(); ++c)
    if (G[c].size() && G[c].cwiseAbs().maxCoeff() > 0.0) used.push_back(c);
  std::vector<int> starts{0};
  for (int s : record_starts) {
    if (s <= starts.back() || s >= N)
      throw ModelError("colored_information: record starts must increase within the " + std::to_string(N) + " rows");
    starts.push_back(s);
  }
  starts.push_back(N);
  MatrixX B = MatrixX::Zero(np, np);
  if (used.empty()) return B;
  for (size_t i = 0; i + 1 < starts.size(); ++i) add_record(G, E, used, starts[i], starts[i + 1] - starts[i], max_lag, B);
  return B;
}

}  // namespace alexcore
