#pragma once

#include <string>
#include <vector>

#include "fruitpack/joint_velocity_controller.hpp"

namespace fruitpack {

// The hardware side of a joint-velocity interface, ROS-free (fruitpack_control wraps it as a
// ros_control controller in place of the plain JointGroupVelocityController): it writes the
// latest accepted command while that is younger than the command timeout, within the
// velocity, acceleration, jerk and position limits, and ramps to zero within the same limits
// when the command grows old (the sender died or the link is cut), when a command is refused
// (wrong size or non-finite), on stop(), or when the joint state is not finite. The plain
// controller instead keeps its last command for ever.
class VelocityCommandGuard {
 public:
  VelocityCommandGuard(ControllerLimits limits, double command_timeout);

  // A new command received at time t (s). Returns "" or why it was refused (then the guard
  // brakes until the next accepted command).
  std::string setCommand(const std::vector<double>& velocities, double t);
  // E-stop: brake to zero and ignore the held command until a new one is accepted.
  void stop(const std::string& why);
  // One control period: the velocities to write for joint positions q at time t.
  ArmVector update(double t, const ArmVector& q, double period);

  bool commandFresh(double t) const;
  bool braking() const { return braking_; }  // the last update aimed at zero
  const std::string& stopReason() const { return stop_reason_; }
  const ArmVector& lastCommand() const { return v_; }
  const ArmVector& lastAcceleration() const { return a_; }
  double commandTimeout() const { return timeout_; }
  // Bound on the time to stop from the current output (SPEC): max_j |v|/a + a/j + 2 ms.
  double stopTimeBound() const;

 private:
  ControllerLimits limits_;
  double timeout_;
  bool has_command_ = false;
  ArmVector command_ = ArmVector::Zero();
  double command_time_ = 0.0;
  bool braking_ = true;
  std::string stop_reason_ = "no command yet";
  ArmVector v_ = ArmVector::Zero(), a_ = ArmVector::Zero();
};

}  // namespace fruitpack
