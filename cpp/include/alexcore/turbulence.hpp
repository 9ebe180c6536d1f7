// Dryden turbulence, MIL-F-8785C low-altitude form (alex-reference section 5,
// effect `turbulence`): a realisation of the gust components along heading,
// right and down, as a time series. See docs/sensors.md.
#pragma once

#include <cstdint>

#include "alexcore/spatial.hpp"

namespace alexcore {

// Intensities and scale lengths (SI) at an altitude. h in ft is clamped to
// [10, 1000] ft (the low-altitude form's range): sigma_w = 0.1 W20,
// sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4, L_w = h,
// L_u = L_v = h / (0.177 + 0.000823 h)^1.2.
struct DrydenScales {
  Vector3 sigma;   // u, v, w [m/s]
  Vector3 length;  // L_u, L_v, L_w [m]
};
DrydenScales dryden_scales(double w20_ms, double altitude_m);

// Gusts (u along heading, v right, w down) [m/s] at t = k dt, k = 0 .. floor(duration / dt):
// N x 3. u through sigma sqrt(2T/pi)/(1 + Ts), v and w through
// sigma sqrt(T/pi)(1 + sqrt(3) T s)/(1 + T s)^2, T = L / V, driven by white
// noise; the filters are discretised exactly and start in their stationary
// distribution, so every sample has variance sigma^2. The noise is
// std::mt19937_64 with a Box-Muller transform of our own (portable: the
// standard fixes the engine, not std::normal_distribution).
MatrixX turbulence_series(double w20_ms, double altitude_m, double airspeed_ms, double dt, double duration,
                          std::uint64_t seed);

}  // namespace alexcore
