#include "kairos/agent/critic_update.hpp"

#include <cmath>
#include <utility>

#include "kairos/agent/bellman.hpp"
#include "kairos/agent/replay_stack.hpp"

namespace kairos::agent {
namespace {

// (a^p, a^q) for a >= 0 from one logarithm, a^x = exp(x ln a): two std::pow
// were half of a learning step's instructions. Relative error a few ulp times
// |x ln a| (below 1e-13 for the residuals here); a = 0 gives what pow gives
// for p, q != 0 (0 for a positive exponent, +inf for a negative one).
inline void two_powers(double a, double p, double q, double& ap, double& aq) {
  const double l = std::log(a);
  ap = std::exp(p * l);
  aq = std::exp(q * l);
}

}  // namespace

void ResidualObjective::add(const Vec& delta_phi, double rho, double k1, double k2) {
  if (count_ == static_cast<int>(terms_.size())) terms_.emplace_back();
  auto& t = terms_[static_cast<std::size_t>(count_++)];
  t.delta_phi = delta_phi;  // a reused term keeps its storage (same size: no allocation)
  t.rho = rho, t.mu = regressor_norm(delta_phi), t.k1 = k1, t.k2 = k2;
}

double ResidualObjective::value(const Vec& w) const {
  ResidualPowers at;
  return value(w, at);
}

double ResidualObjective::value(const Vec& w, ResidualPowers& at) const {
  const auto n = static_cast<std::size_t>(count_);
  if (at.delta.size() < n) at.delta.resize(n), at.power1.resize(n), at.power2.resize(n);
  at.dimension = w.size();
  double v = 0.0;
  for (std::size_t q = 0; q < n; ++q) {
    const auto& t = terms_[q];
    const double d = bellman_residual(w, t.delta_phi, t.rho);
    const double a = std::abs(d);
    double a1, a2;
    two_powers(a, e_.gamma1, e_.gamma2, a1, a2);
    at.delta[q] = d, at.power1[q] = a1, at.power2[q] = a2;
    // k1 |delta|^(g1+1) / (g1+1) + k2 |delta|^(g2+1) / (g2+1), over mu
    v += a * (t.k1 * a1 / (e_.gamma1 + 1.0) + t.k2 * a2 / (e_.gamma2 + 1.0)) / t.mu;
  }
  return v;
}

void ResidualObjective::gradient(const ResidualPowers& at, Vec& g) const {
  g.setZero(at.dimension);
  for (std::size_t q = 0; q < static_cast<std::size_t>(count_); ++q) {
    const auto& t = terms_[q];
    const double s = (at.delta[q] > 0) - (at.delta[q] < 0);
    g += (s * (t.k1 * at.power1[q] + t.k2 * at.power2[q]) / t.mu) * t.delta_phi;
  }
}

void ResidualObjective::gradient(const Vec& w, Vec& g) const {
  ResidualPowers at;
  value(w, at);
  gradient(at, g);
}

Vec ResidualObjective::gradient(const Vec& w) const {
  Vec g;
  gradient(w, g);
  return g;
}

void ResidualObjective::hessian(const ResidualPowers& at, Mat& h, double floor) const {
  h.setZero(at.dimension, at.dimension);
  double f1 = 0, f2 = 0;  // floor^(g-1), for the residuals below the floor
  two_powers(floor, e_.gamma1 - 1.0, e_.gamma2 - 1.0, f1, f2);
  for (std::size_t q = 0; q < static_cast<std::size_t>(count_); ++q) {
    const auto& t = terms_[q];
    const double a = std::abs(at.delta[q]);
    const bool above = a > floor;
    const double a1 = above ? at.power1[q] / a : f1, a2 = above ? at.power2[q] / a : f2;  // |delta|^(g-1)
    const double c = (t.k1 * e_.gamma1 * a1 + t.k2 * e_.gamma2 * a2) / t.mu;
    h.selfadjointView<Eigen::Lower>().rankUpdate(t.delta_phi, c);
  }
  for (Eigen::Index c = 1; c < h.cols(); ++c)  // the upper triangle from the lower
    for (Eigen::Index r = 0; r < c; ++r) h(r, c) = h(c, r);
}

void ResidualObjective::hessian(const Vec& w, Mat& h, double floor) const {
  ResidualPowers at;
  value(w, at);
  hessian(at, h, floor);
}

void euler_update(const ResidualObjective& objective, const Vec& w, double step, Vec& out, CriticUpdateWorkspace& ws) {
  objective.value(w, ws.at);
  objective.gradient(ws.at, ws.grad);
  out = w - step * ws.grad;
}

Vec euler_update(const ResidualObjective& objective, const Vec& w, double step) {
  CriticUpdateWorkspace ws;
  Vec out;
  euler_update(objective, w, step, out, ws);
  return out;
}

void proximal_update(const ResidualObjective& objective, const Vec& w, double step, int iterations, Vec& v,
                     CriticUpdateWorkspace& ws) {
  v = w;
  if (objective.terms() == 0) return;
  const double inv = 1.0 / step;
  // The proximal objective at x; the residual powers at x go to `at`, for
  // the gradient and Hessian there if x becomes the next iterate.
  auto prox = [&](const Vec& x, ResidualPowers& at) { return objective.value(x, at) + 0.5 * inv * (x - w).squaredNorm(); };
  double f = prox(v, ws.at);
  for (int it = 0; it < iterations; ++it) {
    objective.gradient(ws.at, ws.grad);
    ws.grad += inv * (v - w);
    const double gnorm = ws.grad.norm();
    if (!(gnorm > 1e-14 * (1.0 + inv * v.norm()))) break;
    objective.hessian(ws.at, ws.hessian);
    ws.hessian.diagonal().array() += inv;
    ws.ldlt.compute(ws.hessian);
    ws.dir = ws.ldlt.solve(ws.grad);
    ws.dir = -ws.dir;
    if (!ws.dir.allFinite() || ws.dir.dot(ws.grad) >= 0) {
      objective.hessian(ws.at, ws.hessian);
      ws.dir = -ws.grad / (ws.hessian.norm() + inv);
    }
    // A direction that is not finite (an objective that overflowed, on a
    // diverging critic) makes every candidate non-finite, and the line search
    // accepts none: stop here instead of trying all 40 (the same iterate).
    if (!ws.dir.allFinite()) break;
    // Armijo backtracking: accept only a decrease of the proximal objective.
    double t = 1.0;
    bool moved = false;
    for (int ls = 0; ls < 40; ++ls, t *= 0.5) {
      ws.candidate = v + t * ws.dir;
      const double fc = prox(ws.candidate, ws.trial);
      if (std::isfinite(fc) && fc <= f + 1e-4 * t * ws.grad.dot(ws.dir)) {
        v = ws.candidate;
        f = fc;
        std::swap(ws.at, ws.trial);  // the powers at the new iterate (vectors swap: no copy, no allocation)
        moved = true;
        break;
      }
    }
    if (!moved) break;
  }
}

Vec proximal_update(const ResidualObjective& objective, const Vec& w, double step, int iterations) {
  CriticUpdateWorkspace ws;
  Vec out;
  proximal_update(objective, w, step, iterations, out, ws);
  return out;
}

}  // namespace kairos::agent
