#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "fruitpack/joint_velocity_controller.hpp"
#include "panda_limits.hpp"

namespace {

using namespace fruitpack;

using fruitpack::testing::pandaLimits;

const ArmVector kReady = (ArmVector() << 0, -0.785, 0, -2.356, 0, 1.571, 0.785).finished();

// Runs the controller on an ideal velocity-controlled arm and checks every command.
struct LimitChecker {
  ControllerLimits lim = pandaLimits();
  ArmVector v_prev = ArmVector::Zero(), a_prev = ArmVector::Zero();
  double worst_v = 0, worst_a = 0, worst_j = 0;  // as fractions of the limits
  bool all_finite = true;

  void check(const ArmVector& v, double dt) {
    all_finite = all_finite && v.allFinite();
    const ArmVector a = (v - v_prev) / dt, jerk = (a - a_prev) / dt;
    for (int j = 0; j < 7; ++j) {
      worst_v = std::max(worst_v, std::abs(v[j]) / lim.velocity_max[j]);
      worst_a = std::max(worst_a, std::abs(a[j]) / lim.acceleration_max[j]);
      worst_j = std::max(worst_j, std::abs(jerk[j]) / lim.jerk_max[j]);
    }
    v_prev = v;
    a_prev = a;
  }
  void expectWithinLimits() const {
    EXPECT_TRUE(all_finite);
    EXPECT_LE(worst_v, 1.0 + 1e-9);
    EXPECT_LE(worst_a, 1.0 + 1e-6);
    EXPECT_LE(worst_j, 1.0 + 1e-6);
  }
};

ReferencePlan randomPlan(std::mt19937& rng, int n, double scale, bool adversarial) {
  ReferencePlan p;
  std::normal_distribution<double> g(0.0, scale);
  p.states.push_back(kReady);
  for (int t = 0; t < n; ++t) {
    ArmVector u;
    for (int j = 0; j < 7; ++j) u[j] = g(rng);
    if (adversarial && t % 7 == 3) u *= 1e3;  // steps far over the limits
    if (adversarial && t % 11 == 5) u = -u;   // sudden reversals
    p.controls.push_back(u);
    p.states.push_back(p.states.back() + 0.05 * u);
    p.gains.push_back(-2.0 * ArmMatrix::Identity());
  }
  return p;
}

TEST(JointVelocityController, NeverExceedsVelocityAccelerationOrJerkLimits) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 40; ++trial) {
    const bool adversarial = trial % 2 == 1;
    JointVelocityController c(pandaLimits());
    const ReferencePlan plan = randomPlan(rng, 40, adversarial ? 3.0 : 0.5, adversarial);
    ASSERT_EQ(c.start(plan, 0.0), "");
    LimitChecker check;
    ArmVector q = kReady;
    for (int k = 0; k < 3000; ++k) {
      const ArmVector v = c.update(k * 0.001, q, 0.001);
      check.check(v, 0.001);
      q += 0.001 * v;
      ASSERT_TRUE((q.array() >= c.limits().position_min.array()).all() &&
                  (q.array() <= c.limits().position_max.array()).all())
          << "joint limit crossed at step " << k;
    }
    check.expectWithinLimits();
  }
}

TEST(JointVelocityController, NonFiniteInputNeverReachesTheOutput) {
  JointVelocityController c(pandaLimits());
  std::mt19937 rng(2);
  ReferencePlan plan = randomPlan(rng, 20, 0.5, false);
  ASSERT_EQ(c.start(plan, 0.0), "");
  LimitChecker check;
  ArmVector q = kReady;
  for (int k = 0; k < 300; ++k) check.check(c.update(k * 0.001, q, 0.001), 0.001);
  ArmVector bad = q;
  bad[3] = std::numeric_limits<double>::quiet_NaN();
  for (int k = 300; k < 1000; ++k) {
    check.check(c.update(k * 0.001, k % 3 ? bad : q, 0.001), 0.001);
  }
  check.check(c.update(std::nan(""), q, 0.001), 0.001);
  check.check(c.update(1.0, q, std::numeric_limits<double>::infinity()), 0.001);
  check.expectWithinLimits();
  EXPECT_NE(c.mode(), ControllerMode::Tracking);
  plan.controls[4][2] = std::numeric_limits<double>::infinity();
  EXPECT_NE(c.start(plan, 0.0), "");  // refused whole
  EXPECT_NE(c.start(randomPlan(rng, 5, 0.1, false), 0.0, 1.5), "");
}

TEST(JointVelocityController, StopsWithinTheStopTimeBound) {
  for (int joint = 0; joint < 7; ++joint) {
    JointVelocityController c(pandaLimits());
    ReferencePlan plan;
    plan.states.push_back(kReady);
    for (int t = 0; t < 100; ++t) {
      ArmVector u = ArmVector::Zero();
      u[joint] = 0.9 * pandaLimits().velocity_max[joint] * (joint == 5 ? 1 : -1);
      plan.controls.push_back(u);
      plan.states.push_back(plan.states.back() + 0.05 * u);
    }
    ASSERT_EQ(c.start(plan, 0.0), "");
    ArmVector q = kReady;
    LimitChecker check;
    int k = 0;
    for (; k < 400; ++k) {
      const ArmVector v = c.update(k * 0.001, q, 0.001);
      check.check(v, 0.001);
      q += 0.001 * v;
    }
    const double bound = c.stopTimeBound();
    c.stop("e-stop");
    int steps = 0;
    while (c.lastCommand().cwiseAbs().maxCoeff() > 0.0 && steps < 5000) {
      check.check(c.update(k * 0.001, q, 0.001), 0.001);
      q += 0.001 * c.lastCommand();
      ++k;
      ++steps;
    }
    EXPECT_LE(steps * 0.001, bound) << "joint " << joint;
    EXPECT_NEAR(c.lastStopDuration(), steps * 0.001, 1e-9);
    EXPECT_NEAR(c.lastStopBound(), bound, 1e-9);
    EXPECT_EQ(c.mode(), ControllerMode::Idle);
    check.expectWithinLimits();
  }
}

// A plan from kReady that moves `joint` at speed(t) rad/s for `knots` knots of 0.05 s, with
// feedback gains of `gain` /s on every joint.
ReferencePlan oneJointPlan(int joint, int knots, const std::function<double(int)>& speed, double gain) {
  ReferencePlan plan;
  plan.states.push_back(kReady);
  for (int t = 0; t < knots; ++t) {
    ArmVector u = ArmVector::Zero();
    u[joint] = speed(t);
    plan.controls.push_back(u);
    plan.states.push_back(plan.states.back() + 0.05 * u);
    plan.gains.push_back(-gain * ArmMatrix::Identity());
  }
  return plan;
}

TEST(JointVelocityController, TracksAPlanAndStretchesItInTime) {
  const ReferencePlan plan = oneJointPlan(0, 40, [](int t) { return 0.4 * std::sin(3.14159 * t / 40.0); }, 5.0);
  for (double scaling : {1.0, 0.5}) {
    JointVelocityController c(pandaLimits());
    ASSERT_EQ(c.start(plan, 10.0, scaling), "");
    ArmVector q = kReady;
    int k = 0;
    double worst = 0.0;
    for (; c.mode() != ControllerMode::Idle && k < 20000; ++k) {
      q += 0.001 * c.update(10.0 + k * 0.001, q, 0.001);
      worst = std::max(worst, c.trackingError());
    }
    EXPECT_NEAR(k * 0.001, 2.0 / scaling, 0.15) << "scaling " << scaling;  // 40 knots of 0.05 s, stretched
    EXPECT_LT((q - plan.states.back()).norm(), 1e-3);
    EXPECT_LT(worst, 5e-3);
    EXPECT_TRUE(c.finished());
  }
}

TEST(JointVelocityController, EndsTheHoldOnceTheArmRestsUnderTheFeedback) {
  // An arm with stiction (commands under 2 mrad/s do not move it) comes to rest up to 0.4 mrad
  // from the end under gains of 5/s: the feedback has nothing left to do, so the controller
  // stops right after the plan instead of holding for a second.
  const ReferencePlan plan = oneJointPlan(1, 20, [](int t) { return 0.2 * std::sin(3.14159 * t / 20.0); }, 5.0);
  JointVelocityController c(pandaLimits());
  ASSERT_EQ(c.start(plan, 0.0, 1.0), "");
  ArmVector q = kReady;
  int k = 0;
  double error_at_stop = -1.0, stop_time = -1.0;
  for (; c.mode() != ControllerMode::Idle && k < 5000; ++k) {
    const bool tracking = c.mode() == ControllerMode::Tracking;
    ArmVector v = c.update(k * 0.001, q, 0.001);
    if (tracking && c.mode() != ControllerMode::Tracking) {
      error_at_stop = (q - plan.states.back()).cwiseAbs().maxCoeff();
      stop_time = k * 0.001;
    }
    for (int j = 0; j < kArmDof; ++j) {
      if (std::abs(v[j]) < 2e-3) v[j] = 0.0;  // stiction
    }
    q += 0.001 * v;
  }
  EXPECT_TRUE(c.finished());
  EXPECT_GT(stop_time, 1.0 - 1e-9);
  EXPECT_LT(stop_time, 1.0 + 0.1) << "held " << stop_time - 1.0 << " s after the plan's end";
  EXPECT_LT(error_at_stop, 5e-4);
  EXPECT_GT(error_at_stop, 1e-4) << "stiction should leave an offset";
}

TEST(JointVelocityController, EndsTheHoldWhenOnlyTheNullSpaceErrorIsLeft) {
  // Gains that act on the pose error leave the arm's self-motion uncorrected: an arm that starts
  // 10 mrad off the plan along that direction stays there, and the hold must not wait for it.
  const ArmVector n = ArmVector::Ones().normalized();
  const ArmMatrix gains = -5.0 * (ArmMatrix::Identity() - n * n.transpose());
  ReferencePlan plan;
  plan.states.assign(21, kReady);
  plan.controls.assign(20, ArmVector::Zero());
  plan.gains.assign(20, gains);
  JointVelocityController c(pandaLimits());
  ASSERT_EQ(c.start(plan, 0.0, 1.0), "");
  ArmVector q = kReady + 0.01 * n;
  int k = 0;
  for (; c.mode() != ControllerMode::Idle && k < 5000; ++k) q += 0.001 * c.update(k * 0.001, q, 0.001);
  EXPECT_TRUE(c.finished());
  EXPECT_LT(k * 0.001, 1.0 + 0.1) << "held " << k * 0.001 - 1.0 << " s after the plan's end";
  EXPECT_NEAR((q - kReady).dot(n), 0.01, 1e-6);

  // 0.2 rad along it is more than self-motion drift: held for the whole second, as before.
  JointVelocityController far(pandaLimits());
  ASSERT_EQ(far.start(plan, 0.0, 1.0), "");
  q = kReady + 0.2 * n;
  k = 0;
  for (; far.mode() == ControllerMode::Tracking && k < 5000; ++k) q += 0.001 * far.update(k * 0.001, q, 0.001);
  EXPECT_NEAR(k * 0.001, 2.0, 0.005);
}

TEST(JointVelocityController, APlanEndingAtSpeedIsHeldUntilTheArmRestsAtItsEnd) {
  // The last knots still move joint 2 at 0.3 rad/s: the arm passes the end at speed, and
  // stopping there would overshoot it by the braking distance.
  const ReferencePlan plan = oneJointPlan(1, 20, [](int t) { return 0.3 * t / 19.0; }, 20.0);  // gains as the iLQR's
  JointVelocityController c(pandaLimits());
  ASSERT_EQ(c.start(plan, 0.0, 1.0), "");
  ArmVector q = kReady;
  int k = 0;
  double speed_at_stop = -1.0;
  for (; c.mode() != ControllerMode::Idle && k < 5000; ++k) {
    const bool tracking = c.mode() == ControllerMode::Tracking;
    const ArmVector v = c.update(k * 0.001, q, 0.001);
    if (tracking && c.mode() != ControllerMode::Tracking) speed_at_stop = v.cwiseAbs().maxCoeff();
    q += 0.001 * v;
  }
  EXPECT_TRUE(c.finished());
  EXPECT_GE(speed_at_stop, 0.0);
  EXPECT_LT(speed_at_stop, 5e-3);
  EXPECT_LT((q - plan.states.back()).cwiseAbs().maxCoeff(), 5e-3 / 20.0 + 1e-5);  // rest velocity / gain
  EXPECT_LT(k * 0.001, 2.0) << "the hold ran out";
}

}  // namespace

namespace {

TEST(JointVelocityController, LimitsHoldAtOtherPeriodsAndStopsMidAccelerationMeetTheBound) {
  std::mt19937 rng(4);
  for (double period : {0.0013, 0.002, 0.0007}) {
    for (int trial = 0; trial < 10; ++trial) {
      JointVelocityController c(pandaLimits());
      ASSERT_EQ(c.start(randomPlan(rng, 30, 2.0, true), 0.0), "");
      LimitChecker check;
      ArmVector q = kReady;
      std::uniform_int_distribution<int> when(50, 1500);
      const int stop_at = when(rng);
      double bound = 0.0;
      int k = 0;
      for (; k < stop_at; ++k) {
        const ArmVector v = c.update(k * period, q, period);
        check.check(v, period);
        q += period * v;
      }
      bound = c.stopTimeBound();  // SPEC: from the velocity alone, whatever the acceleration
      c.stop("e-stop");
      if (c.mode() == ControllerMode::Idle) continue;  // the plan had already ended: nothing to stop
      double stopping = 0.0;
      while (c.mode() != ControllerMode::Idle && stopping < 1.0) {
        check.check(c.update(k * period, q, period), period);
        q += period * c.lastCommand();
        stopping += period;
        ++k;
      }
      EXPECT_LE(c.lastStopDuration(), bound + period) << "period " << period;
      check.expectWithinLimits();
    }
  }
}

TEST(PlanProblem, APlanMustFollowItsControlsAndStayInsideTheJointLimits) {
  const ControllerLimits lim = pandaLimits();
  std::mt19937 rng(4);
  ReferencePlan plan = randomPlan(rng, 20, 0.2, false);
  EXPECT_EQ(planProblem(plan, lim), "");
  ReferencePlan fast = plan;  // the controls of a plan that stands still: 1e6 rad/s
  for (std::size_t k = 1; k < fast.states.size(); ++k) fast.states[k] = kReady;
  for (auto& u : fast.controls) u.setConstant(1e6);
  EXPECT_EQ(planProblem(fast, lim), "plan controls do not lead from state 0 to state 1");
  ReferencePlan off = plan;
  off.states[7][3] += 0.01;  // one knot off by 10 mrad
  EXPECT_EQ(planProblem(off, lim), "plan controls do not lead from state 6 to state 7");
  ReferencePlan beyond = plan;
  for (std::size_t k = 0; k < beyond.controls.size(); ++k) {  // consistent, but out through joint 4's limit
    beyond.controls[k][3] = 1.0;
    beyond.states[k + 1] = beyond.states[k] + beyond.dt * beyond.controls[k];
  }
  beyond.states.back()[3] = lim.position_max[3] + 0.1;
  beyond.controls.back()[3] = (beyond.states.back()[3] - beyond.states[beyond.states.size() - 2][3]) / beyond.dt;
  EXPECT_EQ(planProblem(beyond, lim).rfind("plan state 20 is outside the joint limits (joint 4 at", 0), 0u)
      << planProblem(beyond, lim);
  // An arm a few mrad past a limit (a contact pushed it there in simulation) may start a plan
  // back inside, as the planner plans one from there; 2 cm of a radian past is no arm state.
  for (const double past : {0.005, 0.02}) {
    ReferencePlan back = plan;
    back.states[0][3] = lim.position_max[3] + past;
    back.controls[0][3] = (back.states[1][3] - back.states[0][3]) / back.dt;
    EXPECT_EQ(planProblem(back, lim).empty(), past < fruitpack::kJointLimitTolerance) << past << " rad past the limit";
  }
  ReferencePlan nan = plan;
  nan.states[3][0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(planProblem(nan, lim), "plan states must be finite");
  nan = plan;
  nan.controls[2][1] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(planProblem(nan, lim), "plan controls do not lead from state 2 to state 3");
  ReferencePlan short_plan = plan;
  short_plan.states.pop_back();
  EXPECT_EQ(planProblem(short_plan, lim), "a plan needs N controls and N + 1 states");
}

}  // namespace
