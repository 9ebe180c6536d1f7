#include <cmath>
#include <limits>

#include "alexcore/estimation/statistics.hpp"

namespace alexcore {

namespace {
// Regularised upper incomplete gamma Q(a, x) (series below a+1, continued fraction above).
double gamma_q(double a, double x) {
  if (x <= 0.0) return 1.0;
  const double lg = std::lgamma(a);
  if (x < a + 1.0) {
    double sum = 1.0 / a, term = sum, ap = a;
    for (int n = 0; n < 1000; ++n) {
      ap += 1.0;
      term *= x / ap;
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-15) break;
    }
    return 1.0 - sum * std::exp(-x + a * std::log(x) - lg);
  }
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-15) break;
  }
  return std::exp(-x + a * std::log(x) - lg) * h;
}
}  // namespace

double chi_square_sf(double x, int dof) { return dof > 0 ? gamma_q(0.5 * dof, 0.5 * x) : 1.0; }

ChannelStatistics channel_statistics(const VectorX& residual, const VectorX& measured,
                                     const VectorX& model, int max_lag) {
  ChannelStatistics s;
  const int N = static_cast<int>(residual.size());
  double se = 0.0, sy = 0.0, sm = 0.0, sum = 0.0;
  for (int k = 0; k < N; ++k) {
    if (!std::isfinite(residual[k])) continue;
    ++s.n;
    sum += residual[k];
    se += residual[k] * residual[k];
    sy += measured[k] * measured[k];
    sm += model[k] * model[k];
  }
  if (s.n == 0) {
    s.mean = s.rms = s.theil = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  s.mean = sum / s.n;
  s.rms = std::sqrt(se / s.n);
  const double den = std::sqrt(sy / s.n) + std::sqrt(sm / s.n);
  s.theil = den > 0.0 ? s.rms / den : 0.0;

  // Autocorrelation of the mean-removed residual over pairs with both samples valid.
  const int L = std::max(0, std::min(max_lag, s.n / 4));
  double c0 = 0.0;
  for (int k = 0; k < N; ++k)
    if (std::isfinite(residual[k])) c0 += (residual[k] - s.mean) * (residual[k] - s.mean);
  c0 /= s.n;
  s.autocorrelation = VectorX::Zero(L);
  int outside = 0;
  const double band = 1.96 / std::sqrt(static_cast<double>(s.n));
  for (int lag = 1; lag <= L; ++lag) {
    double c = 0.0;
    for (int k = 0; k + lag < N; ++k)
      if (std::isfinite(residual[k]) && std::isfinite(residual[k + lag]))
        c += (residual[k] - s.mean) * (residual[k + lag] - s.mean);
    const double r = c0 > 0.0 ? c / s.n / c0 : 0.0;
    s.autocorrelation[lag - 1] = r;
    s.ljung_box += r * r / (s.n - lag);
    if (std::abs(r) > band) ++outside;
  }
  s.ljung_box *= static_cast<double>(s.n) * (s.n + 2);
  s.ljung_box_dof = L;
  s.ljung_box_p = chi_square_sf(s.ljung_box, L);
  s.outside_band = L > 0 ? static_cast<double>(outside) / L : 0.0;
  return s;
}

}  // namespace alexcore
