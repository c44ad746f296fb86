#pragma once
// Classical fourth-order Runge-Kutta step for x' = f(t, x).
#include "kairos/linalg.hpp"

namespace kairos {

template <class F>
Vec rk4_step(const F& f, double t, const Vec& x, double dt) {
  const Vec k1 = f(t, x);
  const Vec k2 = f(t + 0.5 * dt, x + 0.5 * dt * k1);
  const Vec k3 = f(t + 0.5 * dt, x + 0.5 * dt * k2);
  const Vec k4 = f(t + dt, x + dt * k3);
  return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace kairos
