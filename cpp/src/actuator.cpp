#include <cmath>

#include "alexcore/system.hpp"

namespace alexcore {

namespace {
// Commands at t - delay.
void delayed(const Actuator& a, double t, const InputTable& inputs, const VectorX& p, VectorX& u) {
  inputs.eval(t - std::max(0.0, a.delay(p)), u);
}
double play_half_width(const Actuator& a, const VectorX& p) {
  return std::max(0.0, a.friction(p)) / std::max(1e-9, a.k_line(p));
}
}  // namespace

void Actuator::effective(double t, const InputTable& inputs, const VectorX& p, const double* z,
                         VectorX& u) const {
  inputs.eval(t, u);
  VectorX ud;
  delayed(*this, t, inputs, p, ud);
  const int n = static_cast<int>(channels.size());
  for (int k = 0; k < n; ++k) {
    const int c = channels[k];
    double x = has_lag ? z[k] : ud[c];
    if (has_play) x = z[(has_lag ? n : 0) + k];
    u[c] = x;
  }
}

void Actuator::rate(double t, const InputTable& inputs, const VectorX& p, const double* z,
                    double* zdot) const {
  VectorX ud;
  delayed(*this, t, inputs, p, ud);
  const int n = static_cast<int>(channels.size());
  const double T = std::max(1e-3, tau(p)), w = play_half_width(*this, p);
  for (int k = 0; k < n; ++k) {
    const double cmd = ud[channels[k]];
    const double x = has_lag ? z[k] : cmd;
    if (has_lag) zdot[k] = (cmd - x) / T;
    if (has_play) {
      // The trailing edge follows only once the stroke leaves the play band.
      const double e = x - z[(has_lag ? n : 0) + k];
      zdot[(has_lag ? n : 0) + k] = std::copysign(std::max(0.0, std::abs(e) - w), e) / tau_play;
    }
  }
}

void Actuator::steady(double t, const InputTable& inputs, const VectorX& p, double* z) const {
  VectorX ud;
  delayed(*this, t, inputs, p, ud);
  const int n = static_cast<int>(channels.size());
  for (int k = 0; k < n; ++k) {
    if (has_lag) z[k] = ud[channels[k]];
    if (has_play) z[(has_lag ? n : 0) + k] = ud[channels[k]];
  }
}

int System::n_aux() const {
  int n = actuator ? actuator->n_aux() : 0;
  for (const auto& f : forces) n += f->n_aux();
  return n;
}

void effective_inputs(const System& sys, const InputTable& inputs, const VectorX& p, double t, const double* z,
                      VectorX& u) {
  if (sys.actuator)
    sys.actuator->effective(t, inputs, p, z, u);
  else
    inputs.eval(t, u);
}

}  // namespace alexcore
