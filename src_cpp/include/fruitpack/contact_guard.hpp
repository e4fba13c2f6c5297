#pragma once

#include <Eigen/Core>
#include <string>

namespace fruitpack {

using Wrench = Eigen::Matrix<double, 6, 1>;  // force (N) then torque (Nm)

// A guarded move, ROS-free: while armed, the motion must stop once the magnitude of the
// estimated external force at the hand (franka_state_controller's F_ext, K_F_ext_hat_K) passes
// the limit, set below the Panda's cartesian collision thresholds so that the controller ends
// the motion softly where the robot would otherwise stop hard in REFLEX. The force's magnitude
// is taken, so the estimate's frame does not matter. An armed guard with no estimate younger
// than max_age also asks for a stop: a guard that cannot see is no guard.
class ContactGuard {
 public:
  explicit ContactGuard(double max_age = 0.02);

  // Arms the guard for one motion at `force_limit` N (0 disarms). Returns "" or why the limit
  // is refused (negative or non-finite).
  std::string arm(double force_limit);
  void disarm();
  // An estimate of the external wrench at time t (s); a non-finite one is dropped.
  void observe(const Wrench& wrench, double t);
  // "" while an armed guard lets the motion go on at time t, else why it must stop. The first
  // stop for contact latches tripped() until the guard is armed again.
  std::string check(double t);

  bool armed() const { return limit_ > 0.0; }
  bool tripped() const { return tripped_; }
  double forceLimit() const { return limit_; }
  double lastForce() const { return force_; }       // N, magnitude of the latest estimate
  double tripForce() const { return trip_force_; }  // N, the estimate that tripped it (0: none)
  double maxAge() const { return max_age_; }

 private:
  double max_age_;
  double limit_ = 0.0;
  double force_ = 0.0;
  double stamp_ = -1.0;  // < 0: no estimate yet
  bool tripped_ = false;
  double trip_force_ = 0.0;
};

}  // namespace fruitpack
