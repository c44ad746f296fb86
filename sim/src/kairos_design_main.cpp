// kairos-design: the deadline allocation and the gains synthesised from T_p.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>

#include "kairos/deadline.hpp"
#include "kairos/scenario.hpp"
#include "kairos/sim/simulation.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "kairos-design: prints the inverse deadline design of a scenario (Section IV of the paper):\n"
      "the allocation T_p -> (T_W, T_X), the two-power constants, Lambda_X, the state gain lambda_x, and\n"
      "the critic gain alpha_c that a replay stack of informativity sigma_min calls for.\n"
      "With --measure, the scenario is simulated (in process) and the gains at each follower's measured\n"
      "sigma_min are printed too."};
  std::string path;
  std::vector<std::string> sets;
  bool measure = false;
  double scale = 1.0;
  app.add_option("--scenario", path, "scenario YAML file")->required();
  app.add_option("--set", sets, "override a scenario field, key=value (repeatable; a list value replaces the whole list)");
  app.add_flag("--measure", measure, "simulate the scenario and use the measured sigma_min");
  app.add_option("--scale", scale, "initial-error scaling for --measure")->check(CLI::NonNegativeNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    std::vector<kairos::Override> ov;
    for (const auto& s : sets) ov.push_back(kairos::parse_override(s));
    const auto sc = kairos::load_scenario(path, ov);
    const auto d = kairos::design_deadline(sc);
    const auto& e = d.exponents;
    std::printf("scenario %s (%d followers)\n\n", sc.name.c_str(), d.followers);
    std::printf("deadline allocation  T_p = bar T_E + T_W + T_max + T_X\n");
    std::printf("  T_p        %10.4f s   (assigned)\n", d.t_p);
    std::printf("  bar T_E    %10.4f s   (informativity bound%s)\n", d.informativity_bound,
                sc.deadline.informativity_bound ? "" : " = end of the replay interval");
    std::printf("  T_max      %10.4f s   (Bellman window T_i)\n", d.t_max);
    std::printf("  T_W        %10.4f s   (critic horizon, vartheta_T = %g)\n", d.t_w, sc.deadline.allocation);
    std::printf("  T_X        %10.4f s   (state horizon)\n\n", d.t_x);
    const double sigma_h = sc.graph.sigma_min_h();
    std::printf("formation            sigma_min(H) = %.4g: ||chi|| <= %g (residual radius%s) bounds ||e|| by %.4g\n\n",
                sigma_h, sc.deadline.residual_radius,
                sc.deadline.formation_tolerance ? ", from deadline.formation_tolerance" : "", sc.deadline.residual_radius / sigma_h);
    std::printf("two-power constants  gamma1 = %g, gamma2 = %g, mu = %g, nu = %g\n", e.gamma1, e.gamma2, e.mu(), e.nu());
    std::printf("  A_gamma = %.6f  B_gamma = %.6f  C_gamma = %.6f  frak_C_mu_nu = %.6f\n\n", e.a_exponent(),
                e.b_exponent(), d.c_gamma, d.frak_c);
    std::printf("state side\n");
    std::printf("  Lambda_X = frak_C / ((1 - theta_J) T_X)                  = %.6g  (theta_J = %g)\n", d.lambda_cap_x,
                sc.deadline.theta_j);
    std::printf("  rho_iT (Lemma 5; L = %g, bar c = %g, r_Omega = %g)    = %.6g\n", sc.deadline.value_rate_bound,
                sc.deadline.value_bound, sc.deadline.operating_radius, d.rho_window);
    std::printf("  c_i1 = kappa1 bar c^-gamma1 = %.6g, c_i2 = kappa2 bar c^-nu = %.6g\n", d.c1, d.c2);
    std::printf("  lambda_x required                                        = %.6g\n", d.lambda_x_required);
    std::printf("  lambda_x used                                            = %.6g (%s)\n\n", d.lambda_x,
                d.lambda_x_synthesised ? "synthesised" : "set in the scenario");
    std::printf("critic side (M = %d, k1r = %g, k2r = %g, theta_W = %g, cap %g)\n", sc.learning.replay.capacity,
                sc.learning.k1_replay, sc.learning.k2_replay, sc.deadline.theta_w, sc.learning.integrator.alpha_cap);
    std::printf("  %-12s %-14s %-14s %-14s %-14s\n", "sigma_min", "alpha_W", "alpha_X", "alpha_exact", "alpha_c used");
    auto row = [&](const char* label, double sigma, int m) {
      const auto g = kairos::critic_gain(d, sc.learning, sigma, m);
      const double used = sc.learning.integrator.alpha ? *sc.learning.integrator.alpha
                                                       : std::min(g.alpha_required, sc.learning.integrator.alpha_cap);
      std::printf("  %-12s %-14.4g %-14.4g %-14.4g %-14.4g\n", label, g.alpha_w, g.alpha_x, g.alpha_exact, used);
    };
    for (double s : {1e-5, 1e-4, 1e-3, 1e-2, 1e-1}) {
      char lab[32];
      std::snprintf(lab, sizeof lab, "%g", s);
      row(lab, s, sc.learning.replay.capacity);
    }
    if (measure) {
      kairos::sim::Simulation sim(sc, scale);
      sim.run([](const kairos::StepRecord&) {});
      std::printf("\nmeasured (scale %g)\n", scale);
      for (const auto& a : sim.controllers()) {
        char lab[64];
        std::snprintf(lab, sizeof lab, "f%d %.3g", a.index() + 1, a.sigma_min());
        row(lab, a.sigma_min(), a.replay_stack().size());
      }
    }
    return 0;
  } catch (const kairos::UsageError& e) {
    std::fprintf(stderr, "kairos-design: %s\n", e.what());
    return 2;
  } catch (const kairos::ScenarioError& e) {
    std::fprintf(stderr, "kairos-design: bad scenario: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kairos-design: error: %s\n", e.what());
    return 1;
  }
}
