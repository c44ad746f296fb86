#include "kairos/agent/bellman.hpp"

#include <stdexcept>

namespace kairos::agent {

BellmanWindow::BellmanWindow(int window_steps, int basis_size, double dt)
    : window_steps_(window_steps), dt_(dt), phi_(Mat::Zero(basis_size, window_steps + 1)),
      cost_(Vec::Zero(window_steps + 1)) {
  if (window_steps < 1) throw std::invalid_argument("BellmanWindow: window must span at least one step");
}

int BellmanWindow::index(int age) const {
  const int slots = window_steps_ + 1;
  return ((head_ - 1 - age) % slots + slots) % slots;
}

void BellmanWindow::push(const Vec& phi, double running_cost) {
  phi_.col(head_) = phi;
  cost_(head_) = running_cost;
  head_ = (head_ + 1) % (window_steps_ + 1);
  if (count_ <= window_steps_) ++count_;
}

Vec BellmanWindow::delta_phi() const { return phi_.col(index(0)) - phi_.col(index(window_steps_)); }
void BellmanWindow::delta_phi(Vec& out) const { out = phi_.col(index(0)) - phi_.col(index(window_steps_)); }

double BellmanWindow::integral() const {
  // Trapezoid, summed oldest to newest so that the result does not depend on
  // where the ring starts.
  double s = 0.5 * (cost_(index(window_steps_)) + cost_(index(0)));
  for (int age = window_steps_ - 1; age >= 1; --age) s += cost_(index(age));
  return s * dt_;
}

void BellmanWindow::restore(const Mat& phi, const Vec& cost, int head, int count) {
  if (phi.rows() != phi_.rows() || phi.cols() != phi_.cols() || cost.size() != cost_.size() || head < 0 ||
      head > window_steps_ || count < 0 || count > window_steps_ + 1)
    throw std::invalid_argument("Bellman window of a different size (another scenario?)");
  phi_ = phi;
  cost_ = cost;
  head_ = head;
  count_ = count;
}

}  // namespace kairos::agent
