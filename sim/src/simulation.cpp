#include "kairos/sim/simulation.hpp"

namespace kairos::sim {

Simulation::Simulation(const Scenario& s, double scale)
    : scenario_(s),
      design_(agent::design_deadline(s)),
      plant_(s, scale),
      leader_(s.leader, s.time.dt),
      attacker_(s) {
  agents_.reserve(static_cast<std::size_t>(s.followers_count()));
  for (int i = 0; i < s.followers_count(); ++i) agents_.emplace_back(s, i, design_);
}

StepRecord Simulation::step(long k) {
  const int N = scenario_.followers_count();
  const double t = plant_.time();
  StepRecord rec;
  rec.k = k;
  rec.t = t;
  rec.leader = leader_.state();
  rec.followers.resize(static_cast<std::size_t>(N));

  std::vector<agent::NeighbourStatus> status;
  status.reserve(static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i) status.push_back(agents_[static_cast<std::size_t>(i)].status(plant_.state(i)));

  for (int i = 0; i < N; ++i) {
    std::vector<agent::NeighbourStatus> nbs;
    for (int j : scenario_.graph.neighbours(i)) nbs.push_back(status[static_cast<std::size_t>(j)]);
    auto out = agents_[static_cast<std::size_t>(i)].step(k, t, plant_.state(i), nbs, rec.leader);
    auto& f = rec.followers[static_cast<std::size_t>(i)];
    f.x = plant_.state(i);
    f.command = std::move(out.command);
    f.attack = attacker_.injection(i, t);
    f.disturbance = plant_.disturbance(i, t);
    f.chi = std::move(out.chi);
    f.weights = std::move(out.weights);
    f.residual = out.residual;
    f.sigma_min = out.sigma_min;
    f.handovers = out.handovers_accepted;
  }
  return rec;
}

void Simulation::run(const std::function<void(const StepRecord&)>& observer) {
  const long steps = scenario_.time.steps();
  std::vector<Vec> applied(static_cast<std::size_t>(scenario_.followers_count()));
  for (long k = 0; k <= steps; ++k) {
    const StepRecord rec = step(k);
    observer(rec);
    if (k == steps) break;
    for (std::size_t i = 0; i < applied.size(); ++i) applied[i] = rec.followers[i].command + rec.followers[i].attack;
    plant_.step(applied);
    leader_.step();
  }
}

}  // namespace kairos::sim
