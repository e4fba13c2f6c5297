#include "fruitpack/velocity_command_guard.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace fruitpack {

VelocityCommandGuard::VelocityCommandGuard(ControllerLimits limits, double command_timeout)
    : limits_(std::move(limits)), timeout_(command_timeout) {
  if (!(command_timeout > 0.0) || !std::isfinite(command_timeout)) {
    throw std::invalid_argument("the command timeout must be positive (a guard without one is the plain controller)");
  }
}

std::string VelocityCommandGuard::setCommand(const std::vector<double>& velocities, double t) {
  std::string why;
  if (velocities.size() != static_cast<std::size_t>(kArmDof)) {
    std::ostringstream s;
    s << "a command needs " << kArmDof << " velocities, not " << velocities.size();
    why = s.str();
  } else if (!std::all_of(velocities.begin(), velocities.end(), [](double v) { return std::isfinite(v); })) {
    why = "a command with non-finite velocities";
  } else if (!std::isfinite(t)) {
    why = "a command with a non-finite time";
  }
  if (!why.empty()) {
    stop(why + " was refused");
    return why;
  }
  command_ = Eigen::Map<const ArmVector>(velocities.data());
  command_time_ = t;
  has_command_ = true;
  return "";
}

void VelocityCommandGuard::stop(const std::string& why) {
  has_command_ = false;
  stop_reason_ = why;
}

bool VelocityCommandGuard::commandFresh(double t) const {
  return has_command_ && t - command_time_ <= timeout_ && t >= command_time_ - timeout_;
}

double VelocityCommandGuard::stopTimeBound() const {
  double worst = 0.0;
  for (int j = 0; j < kArmDof; ++j) {
    worst = std::max(worst,
                     std::abs(v_[j]) / limits_.acceleration_max[j] + limits_.acceleration_max[j] / limits_.jerk_max[j]);
  }
  return worst + 0.002;
}

ArmVector VelocityCommandGuard::update(double t, const ArmVector& q, double period) {
  if (!(period > 0.0) || !std::isfinite(period)) period = 0.001;
  const bool state_ok = q.allFinite() && std::isfinite(t);
  ArmVector target = ArmVector::Zero();
  if (!state_ok) {
    if (has_command_) stop("non-finite joint state or time");
  } else if (commandFresh(t)) {
    target = command_;
  } else if (has_command_) {
    std::ostringstream s;
    s << "no command for " << (t - command_time_) * 1000.0 << " ms (timeout " << timeout_ * 1000.0 << " ms)";
    stop(s.str());
  }
  braking_ = !state_ok || !has_command_;
  // With the position unknown only the ramp itself limits the motion (no position braking).
  const ArmVector q_safe = state_ok ? q : ArmVector((limits_.position_min + limits_.position_max) / 2.0);
  return limitedVelocityStep(limits_, target, q_safe, period, 1.0, v_, a_);
}

}  // namespace fruitpack
