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
  // Unbiased autocorrelations r_a(m) = E[e_a(k) e_a(k + m)], m = 0 .. L-1 (even in m).
  std::vector<std::vector<double>> r(nc, std::vector<double>(L, 0.0));
  Spectrum power(n), sums, counts;
  for (int a = 0; a < nc; ++a) {
    const int c = used[a];
    const Spectrum e_hat = transform([&](int k) { const double e = E(first + k, c); return std::isfinite(e) ? e : 0.0; });
    const Spectrum mask_hat = transform([&](int k) { return std::isfinite(E(first + k, c)) ? 1.0 : 0.0; });
    for (int f = 0; f < n; ++f) power[f] = std::norm(e_hat[f]);
    fft.inv(sums, power);
    for (int f = 0; f < n; ++f) power[f] = std::norm(mask_hat[f]);
    fft.inv(counts, power);
    for (int m = 0; m < L; ++m) {
      const double pairs = std::round(counts[m].real());
      if (pairs >= 1.0) r[a][m] = sums[m].real() / pairs;
    }
  }
  int lags = L - 1;
  if (max_lag > 0) lags = std::min(max_lag, L - 1);
  if (max_lag < 0) {
    // Twice the longest decorrelation lag of the channels' autocorrelations, at most a tenth of the record.
    int longest = 1;
    for (int a = 0; a < nc; ++a) {
      int m = 1;
      while (m < L - 1 && r[a][0] > 0.0 && std::abs(r[a][m]) >= kDecorrelated * r[a][0]) ++m;
      longest = std::max(longest, m);
    }
    lags = std::max(1, std::min(2 * longest, L / 10));
  }
  // Per channel, B += 1/n sum_f S_a(f) Re[G_hat_a(f)^T conj(G_hat_a(f))] (Parseval), S_a the
  // (real) DFT of the even, lag-weighted r_a; over f = 0 .. n/2, the upper half being conjugate.
  const int nh = n / 2 + 1;
  Spectrum w(n);
  MatrixX Xr(nh, np), Xi(nh, np);
  VectorX c(nh);
  for (int a = 0; a < nc; ++a) {
    std::fill(w.begin(), w.end(), Complex(0.0));
    for (int m = -lags; m <= lags; ++m)
      w[m >= 0 ? m : n + m] = r[a][std::abs(m)] * (max_lag == 0 ? 1.0 : 1.0 - std::abs(m) / (lags + 1.0));
    Spectrum S;
    fft.fwd(S, w);
    for (int f = 0; f < nh; ++f) c[f] = S[f].real() * ((f == 0 || 2 * f == n) ? 1.0 : 2.0) / n;
    for (int p = 0; p < np; ++p) {
      const Spectrum g = transform([&](int k) { return G[used[a]](first + k, p); });
      for (int f = 0; f < nh; ++f) {
        Xr(f, p) = g[f].real();
        Xi(f, p) = g[f].imag();
      }
    }
    B.noalias() += Xr.transpose() * c.asDiagonal() * Xr;
    B.noalias() += Xi.transpose() * c.asDiagonal() * Xi;
  }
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
