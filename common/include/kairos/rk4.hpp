#pragma once
// Classical fourth-order Runge-Kutta step for x' = f(t, x).
#include "kairos/linalg.hpp"

namespace kairos {

// V is the state type (Vec, or SmallVec for a step that allocates nothing).
template <class F, class V>
V rk4_step(const F& f, double t, const V& x, double dt) {
  const V k1 = f(t, x);
  const V k2 = f(t + 0.5 * dt, V(x + 0.5 * dt * k1));
  const V k3 = f(t + 0.5 * dt, V(x + 0.5 * dt * k2));
  const V k4 = f(t + dt, V(x + dt * k3));
  return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace kairos
