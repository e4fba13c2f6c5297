#include "fruitpack/joint_velocity_controller.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace fruitpack {

namespace {
constexpr double kHoldTime = 1.0;  // s of plan time at most on the final state before stopping
// The hold ends once the arm rests under the plan's last feedback: the command and the feedback
// below kRestVelocity (rad/s) on every joint, a few tenths of a mrad of error under the iLQR's gains
// of 15-20 /s. Not a joint-space tolerance: the gains act on the pose error, so the arm's null-space
// direction is never pulled in (motions in the sim held the full second for 1e-4 rad); nor the
// error alone: plans may end at speed, and a stop while passing the end would overshoot it.
// An arm further than kRestErrorMax (rad) from the end on some joint is held the full second all
// the same: that much offset is no null-space drift but something the feedback misses.
constexpr double kRestVelocity = 5e-3;
constexpr double kRestErrorMax = 0.05;
// Stopping from the tracking acceleration a (in the direction of motion) takes a/j + a^2/(2 j a_max)
// longer than from a = 0; with a = 0.7 a_max that is 1.9 a_max/j, inside the bound's 2 ms
// for every Panda joint (a_max/j = 2 ms).
constexpr double kTrackingAccelerationFraction = 0.7;
}  // namespace

std::string toString(ControllerMode mode) {
  switch (mode) {
    case ControllerMode::Idle:
      return "idle";
    case ControllerMode::Tracking:
      return "tracking";
    case ControllerMode::Stopping:
      return "stopping";
  }
  return "unknown";
}

std::string planProblem(const ReferencePlan& plan, const ControllerLimits& limits, double tolerance) {
  if (plan.controls.empty() || plan.states.size() != plan.controls.size() + 1) {
    return "a plan needs N controls and N + 1 states";
  }
  for (std::size_t k = 0; k < plan.states.size(); ++k) {
    const ArmVector& x = plan.states[k];
    if (!x.allFinite()) return "plan states must be finite";
    for (int j = 0; j < kArmDof; ++j) {
      if (x[j] < limits.position_min[j] - kJointLimitTolerance ||
          x[j] > limits.position_max[j] + kJointLimitTolerance) {
        std::ostringstream s;
        s << "plan state " << k << " is outside the joint limits (joint " << j + 1 << " at " << x[j] << " rad, limits ["
          << limits.position_min[j] << ", " << limits.position_max[j] << "])";
        return s.str();
      }
    }
  }
  for (std::size_t k = 0; k < plan.controls.size(); ++k) {
    const ArmVector step = plan.states[k + 1] - plan.states[k] - plan.dt * plan.controls[k];
    if (!step.allFinite() || step.cwiseAbs().maxCoeff() > tolerance) {
      return "plan controls do not lead from state " + std::to_string(k) + " to state " + std::to_string(k + 1);
    }
  }
  return {};
}

JointVelocityController::JointVelocityController(ControllerLimits limits) : limits_(std::move(limits)) {}

std::string JointVelocityController::start(const ReferencePlan& plan, double t0, double velocity_scaling) {
  if (!(velocity_scaling > 0.0 && velocity_scaling <= 1.0)) return "velocity scaling must be in (0, 1]";
  if (plan.controls.empty() || plan.states.size() != plan.controls.size() + 1) {
    return "a plan needs N controls and N + 1 states";
  }
  if (!plan.gains.empty() && plan.gains.size() != plan.controls.size()) return "a plan needs one gain per control";
  if (!(plan.dt > 0.0) || !std::isfinite(t0)) return "plan dt must be positive and the start time finite";
  for (const auto& x : plan.states)
    if (!x.allFinite()) return "plan states must be finite";
  for (const auto& u : plan.controls)
    if (!u.allFinite()) return "plan controls must be finite";
  for (const auto& k : plan.gains)
    if (!k.allFinite()) return "plan gains must be finite";
  plan_ = plan;
  t0_ = t0;
  scaling_ = velocity_scaling;
  progress_ = 0.0;
  finished_ = false;
  stop_reason_.clear();
  mode_ = ControllerMode::Tracking;
  return {};
}

void JointVelocityController::stop(const std::string& why) {
  if (mode_ != ControllerMode::Stopping && (mode_ == ControllerMode::Tracking || v_.cwiseAbs().maxCoeff() > 0.0)) {
    mode_ = ControllerMode::Stopping;
    stop_elapsed_ = 0.0;
    stop_bound_ = stopTimeBound();
  }
  stop_reason_ = why;
  finished_ = false;
}

double JointVelocityController::stopTimeBound() const {
  double worst = 0.0;
  for (int j = 0; j < kArmDof; ++j) {
    const double a = limits_.acceleration_max[j], jm = limits_.jerk_max[j];
    worst = std::max(worst, std::abs(v_[j]) / a + a / jm);
  }
  return worst + 0.002;
}

ArmVector JointVelocityController::update(double t, const ArmVector& q, double period) {
  ArmVector target = ArmVector::Zero();
  const bool bad_input = !q.allFinite() || !std::isfinite(t) || !(period > 0.0) || !std::isfinite(period);
  if (bad_input) {
    // Nothing to track against: brake with the nominal period, ignoring the position limits'
    // braking (the position is unknown; the stop ramp alone is within the limits).
    if (mode_ == ControllerMode::Tracking) stop("non-finite state or time");
    period = (period > 0.0 && std::isfinite(period)) ? period : 0.001;
  }
  const ArmVector q_safe = q.allFinite() ? q : ArmVector((limits_.position_min + limits_.position_max) / 2.0);
  if (bad_input) {
    const ArmVector out = limit(target, q_safe, period);
    accountStop(period, out);
    return out;
  }
  if (mode_ == ControllerMode::Tracking) {
    const double s = std::max(0.0, (t - t0_) * scaling_);  // time along the plan
    const double duration = plan_.dt * static_cast<double>(plan_.controls.size());
    progress_ = std::min(1.0, s / duration);
    const std::size_t n = plan_.controls.size();
    const double knot = std::floor(std::min(s / plan_.dt, static_cast<double>(n)));
    std::size_t i = static_cast<std::size_t>(knot);
    ArmVector x_ref, u_ref = ArmVector::Zero();
    if (i >= n) {
      x_ref = plan_.states.back();  // hold the end of the plan
      i = n - 1;
      finished_ = true;
    } else {
      const double f = s / plan_.dt - static_cast<double>(i);
      x_ref = (1.0 - f) * plan_.states[i] + f * plan_.states[i + 1];
      u_ref = scaling_ * plan_.controls[i];
    }
    const ArmVector error = q - x_ref;
    tracking_error_ = error.norm();
    target = u_ref;
    if (!plan_.gains.empty()) target += plan_.gains[i] * error;
    if (!target.allFinite()) {
      stop("non-finite command");
      target.setZero();
    }
    // After the plan's end, hold its final state (the feedback pulls the joints in) until the
    // joints are there or the hold time is up, then ramp to zero.
    const bool at_rest = target.cwiseAbs().maxCoeff() < kRestVelocity && v_.cwiseAbs().maxCoeff() < kRestVelocity &&
                         error.cwiseAbs().maxCoeff() < kRestErrorMax;
    if (finished_ && (at_rest || s > duration + kHoldTime)) {
      mode_ = ControllerMode::Stopping;
      stop_elapsed_ = 0.0;
      stop_bound_ = stopTimeBound();
    }
  }
  const ArmVector out = limit(target, q, period);
  accountStop(period, out);
  return out;
}

void JointVelocityController::accountStop(double period, const ArmVector& out) {
  if (mode_ != ControllerMode::Stopping) return;
  stop_elapsed_ += period;
  // At rest: zero command, and the acceleration that brought it there can drop to zero in
  // one step within the jerk limit (so the next zero command is within the limits too).
  const bool unwinds = (a_.cwiseAbs().array() <= limits_.jerk_max.array() * period * (1.0 + 1e-9)).all();
  if (out.cwiseAbs().maxCoeff() == 0.0 && unwinds) {
    mode_ = ControllerMode::Idle;
    stop_duration_ = stop_elapsed_;
  }
}

ArmVector JointVelocityController::limit(const ArmVector& target, const ArmVector& q, double dt) {
  // While tracking, the acceleration keeps a reserve (kTrackingAccelerationFraction) so that a
  // stop that starts mid-acceleration still ends within the SPEC bound; a stop may use the full limit.
  const bool tracking = mode_ == ControllerMode::Tracking;
  return limitedVelocityStep(limits_, tracking ? target : ArmVector::Zero(), q, dt,
                             tracking ? kTrackingAccelerationFraction : 1.0, v_, a_);
}

ArmVector limitedVelocityStep(const ControllerLimits& limits, const ArmVector& target_in, const ArmVector& q, double dt,
                              double acceleration_fraction, ArmVector& v_io, ArmVector& a_io) {
  ArmVector out;
  for (int j = 0; j < kArmDof; ++j) {
    const double vmax = limits.velocity_max[j], amax = limits.acceleration_max[j], jmax = limits.jerk_max[j];
    double target = std::isfinite(target_in[j]) ? target_in[j] : 0.0;
    // Velocity limit, with a small reserve so that the braking below never needs a hard clamp.
    const double vcap = 0.995 * vmax;
    target = std::clamp(target, -vcap, vcap);
    // Position limits: only velocities from which the joint can still stop before the limit
    // (less the margin) at half the acceleration limit.
    const double hi = limits.position_max[j] - limits.position_margin - q[j];
    const double lo = q[j] - (limits.position_min[j] + limits.position_margin);
    target = std::min(target, hi > 0 ? std::sqrt(amax * hi) : 0.0);
    target = std::max(target, lo > 0 ? -std::sqrt(amax * lo) : 0.0);
    // Jerk-limited approach of the target velocity: the acceleration may only be as large as
    // still lets it return to zero at the jerk limit by the time the target is reached. In
    // discrete time (steps of dt) that is a (a + j dt) <= 2 j gap.
    const double v = v_io[j], a = a_io[j];
    const double gap = target - v;
    const double aj = acceleration_fraction * amax;
    const double h = 0.5 * jmax * dt;
    double a_hi = -h + std::sqrt(h * h + 2.0 * jmax * std::max(gap, 0.0));
    double a_lo = h - std::sqrt(h * h + 2.0 * jmax * std::max(-gap, 0.0));
    a_hi = std::min({a_hi, aj, a + jmax * dt});
    a_lo = std::max({a_lo, -aj, a - jmax * dt});
    if (a_lo > a_hi) {  // the jerk limit wins: change the acceleration as fast as allowed
      a_hi = a_lo = (a > 0) ? std::max(a - jmax * dt, -amax) : std::min(a + jmax * dt, amax);
    }
    const double a_new = std::clamp(gap / dt, a_lo, a_hi);
    double v_new = v + a_new * dt;
    // Settle exactly on the target once within one step of it, if the jerk allows.
    if (std::abs(target - v_new) < 1e-12 && std::abs(target - v) / dt - std::abs(a) <= jmax * dt) v_new = target;
    a_io[j] = (v_new - v) / dt;
    out[j] = v_new;
  }
  v_io = out;
  return out;
}

}  // namespace fruitpack
