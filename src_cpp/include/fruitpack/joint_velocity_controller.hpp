#pragma once

#include <string>
#include <vector>

#include "fruitpack/ilqr_planner.hpp"

namespace fruitpack {

struct ControllerLimits {
  ArmVector position_min, position_max;  // rad
  ArmVector velocity_max;                // rad/s
  ArmVector acceleration_max;            // rad/s^2
  ArmVector jerk_max;                    // rad/s^3
  double position_margin = 0.02;         // rad kept clear of each position limit
};

// A plan to track: knots x (states), u (controls), K (gains) at dt.
struct ReferencePlan {
  std::vector<ArmVector> states;
  std::vector<ArmVector> controls;
  std::vector<ArmMatrix> gains;
  double dt = 0.05;
};

// Why `plan` cannot be a trajectory of this arm, or "" when it can: its states must follow its
// controls (x[k+1] = x[k] + dt u[k], as the planner integrates, within `tolerance` rad a knot)
// and stay inside the joint limits (within kJointLimitTolerance). The controller tracks any well-formed plan within its
// limits; this check keeps a plan whose controls would carry the arm away from its own states
// (or out of the workspace) from being started at all.
std::string planProblem(const ReferencePlan& plan, const ControllerLimits& limits, double tolerance = 1e-3);

// One control period of the velocity limits shared by every fruitpack controller: the command
// moves from v_io towards `target` (non-finite entries count as zero) within the velocity,
// acceleration (times acceleration_fraction) and jerk limits, and only at speeds from which
// each joint can still stop before its position limit less the margin. v_io and a_io (the
// last command and its acceleration) are updated; the new command is returned.
ArmVector limitedVelocityStep(const ControllerLimits& limits, const ArmVector& target, const ArmVector& q, double dt,
                              double acceleration_fraction, ArmVector& v_io, ArmVector& a_io);

enum class ControllerMode { Idle, Tracking, Stopping };
std::string toString(ControllerMode mode);

// The 1 kHz joint-velocity control law, ROS-free: u = u_ref + K (q - x_ref) along the plan
// (u_ref held per knot, x_ref interpolated linearly, time stretched by the velocity
// scaling), then limited so that the command never exceeds Franka's velocity, acceleration
// and jerk limits and stops before the joint limits (less a margin). A non-finite input,
// stale state or e-stop ramps the command to zero within the same limits. The loop that
// calls update() differs between simulation (one call per joint state) and hardware (a
// real-time timer); this class does not.
class JointVelocityController {
 public:
  explicit JointVelocityController(ControllerLimits limits);

  // Starts tracking at time t0 (s). Returns an empty string, or why the plan is refused
  // (sizes, non-finite values, scaling outside (0, 1]).
  std::string start(const ReferencePlan& plan, double t0, double velocity_scaling = 1.0);
  // Ramps to zero and drops the plan (e-stop, stale state, preemption). `why` is reported.
  void stop(const std::string& why);

  // One control period: the command for state q measured at time t, `period` after the
  // previous command.
  ArmVector update(double t, const ArmVector& q, double period);

  ControllerMode mode() const { return mode_; }
  double progress() const { return progress_; }             // [0, 1] of the plan's duration
  double trackingError() const { return tracking_error_; }  // |q - x_ref|, rad
  bool finished() const { return finished_; }               // the last plan ran to its end
  const std::string& stopReason() const { return stop_reason_; }
  const ArmVector& lastCommand() const { return v_; }
  const ArmVector& lastAcceleration() const { return a_; }
  const ControllerLimits& limits() const { return limits_; }
  // Bound on the time to stop from the current command (SPEC): max_j |v|/a + a/j + 2 ms.
  double stopTimeBound() const;
  // The last stop ramp: control time from its start to a zero command, and its bound.
  double lastStopDuration() const { return stop_duration_; }
  double lastStopBound() const { return stop_bound_; }

 private:
  ArmVector limit(const ArmVector& target, const ArmVector& q, double period);
  void accountStop(double period, const ArmVector& out);

  ControllerLimits limits_;
  ControllerMode mode_ = ControllerMode::Idle;
  ReferencePlan plan_;
  double t0_ = 0.0, scaling_ = 1.0;
  double progress_ = 0.0, tracking_error_ = 0.0;
  bool finished_ = false;
  std::string stop_reason_;
  ArmVector v_ = ArmVector::Zero(), a_ = ArmVector::Zero();
  double stop_elapsed_ = 0.0, stop_duration_ = 0.0, stop_bound_ = 0.0;
};

}  // namespace fruitpack
