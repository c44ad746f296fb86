#include "kairos/agent/critic_update.hpp"

#include <cmath>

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
  double v = 0.0;
  for (int q = 0; q < count_; ++q) {
    const auto& t = terms_[static_cast<std::size_t>(q)];
    const double a = std::abs(bellman_residual(w, t.delta_phi, t.rho));
    double a1, a2;
    two_powers(a, e_.gamma1 + 1.0, e_.gamma2 + 1.0, a1, a2);
    v += (t.k1 * a1 / (e_.gamma1 + 1.0) + t.k2 * a2 / (e_.gamma2 + 1.0)) / t.mu;
  }
  return v;
}

void ResidualObjective::gradient(const Vec& w, Vec& g) const {
  g.setZero(w.size());
  for (int q = 0; q < count_; ++q) {
    const auto& t = terms_[static_cast<std::size_t>(q)];
    const double d = bellman_residual(w, t.delta_phi, t.rho);
    const double a = std::abs(d);
    const double s = (d > 0) - (d < 0);
    double a1, a2;
    two_powers(a, e_.gamma1, e_.gamma2, a1, a2);
    g += (s * (t.k1 * a1 + t.k2 * a2) / t.mu) * t.delta_phi;
  }
}

Vec ResidualObjective::gradient(const Vec& w) const {
  Vec g;
  gradient(w, g);
  return g;
}

void ResidualObjective::hessian(const Vec& w, Mat& h, double floor) const {
  h.setZero(w.size(), w.size());
  for (int q = 0; q < count_; ++q) {
    const auto& t = terms_[static_cast<std::size_t>(q)];
    const double a = std::max(std::abs(bellman_residual(w, t.delta_phi, t.rho)), floor);
    double a1, a2;
    two_powers(a, e_.gamma1 - 1.0, e_.gamma2 - 1.0, a1, a2);
    const double c = (t.k1 * e_.gamma1 * a1 + t.k2 * e_.gamma2 * a2) / t.mu;
    h.selfadjointView<Eigen::Lower>().rankUpdate(t.delta_phi, c);
  }
  for (Eigen::Index c = 1; c < h.cols(); ++c)  // the upper triangle from the lower
    for (Eigen::Index r = 0; r < c; ++r) h(r, c) = h(c, r);
}

void euler_update(const ResidualObjective& objective, const Vec& w, double step, Vec& out, CriticUpdateWorkspace& ws) {
  objective.gradient(w, ws.grad);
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
  auto prox = [&](const Vec& x) { return objective.value(x) + 0.5 * inv * (x - w).squaredNorm(); };
  double f = prox(v);
  for (int it = 0; it < iterations; ++it) {
    objective.gradient(v, ws.grad);
    ws.grad += inv * (v - w);
    const double gnorm = ws.grad.norm();
    if (!(gnorm > 1e-14 * (1.0 + inv * v.norm()))) break;
    objective.hessian(v, ws.hessian);
    ws.hessian.diagonal().array() += inv;
    ws.ldlt.compute(ws.hessian);
    ws.dir = ws.ldlt.solve(ws.grad);
    ws.dir = -ws.dir;
    if (!ws.dir.allFinite() || ws.dir.dot(ws.grad) >= 0) {
      objective.hessian(v, ws.hessian);
      ws.dir = -ws.grad / (ws.hessian.norm() + inv);
    }
    // Armijo backtracking: accept only a decrease of the proximal objective.
    double t = 1.0;
    bool moved = false;
    for (int ls = 0; ls < 40; ++ls, t *= 0.5) {
      ws.candidate = v + t * ws.dir;
      const double fc = prox(ws.candidate);
      if (std::isfinite(fc) && fc <= f + 1e-4 * t * ws.grad.dot(ws.dir)) {
        v = ws.candidate;
        f = fc;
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
