#include "kairos/attacker/attacker.hpp"

namespace kairos::attacker {

Vec Attacker::injection(int index, double t) const {
  Vec u = Vec::Zero(scenario_.m);
  for (const auto& a : scenario_.attacks)
    if (a.target == index + 1) u += a.signal.value(t);
  return u;
}

bool Attacker::active(int index, double t) const {
  for (const auto& a : scenario_.attacks)
    if (a.target == index + 1 && a.signal.active(t)) return true;
  return false;
}

}  // namespace kairos::attacker
