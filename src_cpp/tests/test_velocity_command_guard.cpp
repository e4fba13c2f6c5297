#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "fruitpack/velocity_command_guard.hpp"
#include "panda_limits.hpp"

namespace {

using namespace fruitpack;
using fruitpack::testing::pandaLimits;

const ArmVector kReady = (ArmVector() << 0, -0.785, 0, -2.356, 0, 1.571, 0.785).finished();
constexpr double kDt = 0.001;

std::vector<double> toStd(const ArmVector& v) { return {v.data(), v.data() + kArmDof}; }

// An ideal velocity-controlled arm under the guard, checking every output against the limits.
struct GuardedArm {
  ControllerLimits lim = pandaLimits();
  VelocityCommandGuard guard{pandaLimits(), 0.02};
  ArmVector q = kReady, v_prev = ArmVector::Zero(), a_prev = ArmVector::Zero();
  double t = 0.0, worst_v = 0, worst_a = 0, worst_j = 0;
  bool finite = true;

  // One period; `measured` replaces the joint state the guard is given (a corrupt reading).
  ArmVector step(const ArmVector* measured = nullptr) {
    t += kDt;
    const ArmVector v = guard.update(t, measured ? *measured : q, kDt);
    finite = finite && v.allFinite();
    const ArmVector a = (v - v_prev) / kDt, jerk = (a - a_prev) / kDt;
    for (int j = 0; j < kArmDof; ++j) {
      worst_v = std::max(worst_v, std::abs(v[j]) / lim.velocity_max[j]);
      worst_a = std::max(worst_a, std::abs(a[j]) / lim.acceleration_max[j]);
      worst_j = std::max(worst_j, std::abs(jerk[j]) / lim.jerk_max[j]);
    }
    v_prev = v;
    a_prev = a;
    q += v * kDt;
    return v;
  }
  void expectWithinLimits() const {
    EXPECT_TRUE(finite);
    EXPECT_LE(worst_v, 1.0 + 1e-9);
    EXPECT_LE(worst_a, 1.0 + 1e-6);
    EXPECT_LE(worst_j, 1.0 + 1e-6);
  }
};

TEST(VelocityCommandGuard, FollowsAFreshCommandAndBrakesWithinTheStopBoundWhenItStops) {
  GuardedArm arm;
  const ArmVector cmd = (ArmVector() << 0.8, -0.5, 0.6, 0.4, -0.9, 0.7, 1.0).finished();
  double last_command = 0.0;
  for (int k = 0; k < 600; ++k) {  // 0.6 s of commands at 1 kHz: reaches them
    ASSERT_EQ(arm.guard.setCommand(toStd(cmd), arm.t), "");
    last_command = arm.t;
    arm.step();
  }
  EXPECT_LT((arm.guard.lastCommand() - cmd).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_FALSE(arm.guard.braking());
  const double bound = arm.guard.stopTimeBound();
  while (!arm.guard.braking()) {  // the held command stands for the timeout (20 ms)
    EXPECT_LT((arm.guard.lastCommand() - cmd).cwiseAbs().maxCoeff(), 1e-9);
    arm.step();
    ASSERT_LT(arm.t - last_command, 0.1);
  }
  const double braking_from = arm.t;  // the ramp starts in the first period past the timeout
  EXPECT_GT(braking_from - last_command, 0.02);
  EXPECT_LE(braking_from - last_command, 0.02 + kDt + 1e-9);
  EXPECT_NE(arm.guard.stopReason().find("no command for"), std::string::npos) << arm.guard.stopReason();
  double stopped_at = -1.0;
  for (int k = 0; k < 1000 && stopped_at < 0; ++k) {
    if (arm.step().cwiseAbs().maxCoeff() == 0.0) stopped_at = arm.t;
  }
  ASSERT_GT(stopped_at, 0.0);
  EXPECT_LE(stopped_at - braking_from + kDt, bound) << "bound " << bound;          // (its first period included)
  for (int k = 0; k < 100; ++k) EXPECT_EQ(arm.step().cwiseAbs().maxCoeff(), 0.0);  // and stays at rest
  arm.expectWithinLimits();
}

TEST(VelocityCommandGuard, RefusesMalformedCommandsWithAReasonAndBrakes) {
  GuardedArm arm;
  const ArmVector cmd = ArmVector::Constant(0.5);
  for (int k = 0; k < 300; ++k) {
    arm.guard.setCommand(toStd(cmd), arm.t);
    arm.step();
  }
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(arm.guard.setCommand({0.1, 0.2}, arm.t), "a command needs 7 velocities, not 2");
  EXPECT_EQ(arm.guard.setCommand({0, 0, nan, 0, 0, 0, 0}, arm.t), "a command with non-finite velocities");
  EXPECT_EQ(arm.guard.setCommand({0, 0, 0, 0, inf, 0, 0}, arm.t), "a command with non-finite velocities");
  EXPECT_EQ(arm.guard.setCommand(toStd(cmd), nan), "a command with a non-finite time");
  // refused: the guard brakes at once instead of holding the last good command
  const ArmVector before = arm.guard.lastCommand();
  const ArmVector after = arm.step();
  EXPECT_LT(after.cwiseAbs().maxCoeff(), before.cwiseAbs().maxCoeff());
  int steps = 0;
  while (arm.step().cwiseAbs().maxCoeff() > 0.0 && steps < 1000) ++steps;
  EXPECT_LT(steps, 200);
  arm.expectWithinLimits();
}

TEST(VelocityCommandGuard, NeverPassesAnOverLimitOrNonFiniteCommandOn) {
  GuardedArm arm;
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0.0, 3.0);
  std::uniform_int_distribution<int> kind(0, 9);
  for (int k = 0; k < 20000; ++k) {
    std::vector<double> cmd(kArmDof);
    for (auto& v : cmd) v = g(rng) * (kind(rng) == 0 ? 1e4 : 1.0);  // some far over the limits
    const int k_kind = kind(rng);
    if (k_kind == 1) cmd[k % kArmDof] = std::numeric_limits<double>::quiet_NaN();
    if (k_kind == 2) cmd.resize(3);
    if (k_kind != 3) arm.guard.setCommand(cmd, arm.t);  // sometimes nothing arrives
    ArmVector corrupt = arm.q;
    corrupt[2] = std::numeric_limits<double>::quiet_NaN();
    arm.step(kind(rng) == 4 ? &corrupt : nullptr);
    for (int j = 0; j < kArmDof; ++j) {
      ASSERT_GE(arm.q[j], arm.lim.position_min[j]) << "joint " << j << " at step " << k;
      ASSERT_LE(arm.q[j], arm.lim.position_max[j]) << "joint " << j << " at step " << k;
    }
  }
  arm.expectWithinLimits();
}

TEST(VelocityCommandGuard, StopsEachJointBeforeItsPositionLimit) {
  GuardedArm arm;
  const ArmVector towards = (ArmVector() << 2.0, 2.0, -2.0, 2.0, 2.5, 2.5, 2.5).finished();
  for (int k = 0; k < 4000; ++k) {
    arm.guard.setCommand(toStd(towards), arm.t);
    arm.step();
  }
  for (int j = 0; j < kArmDof; ++j) {
    const double limit = towards[j] > 0 ? arm.lim.position_max[j] : arm.lim.position_min[j];
    EXPECT_LT(std::abs(limit - arm.q[j]), 0.05) << "joint " << j << " came near its limit";
    EXPECT_GE(std::abs(limit - arm.q[j]), arm.lim.position_margin * 0.5) << "joint " << j;
  }
  EXPECT_LT(arm.guard.lastCommand().cwiseAbs().maxCoeff(), 1e-6);
  arm.expectWithinLimits();
}

TEST(VelocityCommandGuard, AStopHoldsUntilTheNextCommandAndATimeoutMustBePositive) {
  GuardedArm arm;
  for (int k = 0; k < 200; ++k) {
    arm.guard.setCommand(toStd(ArmVector::Constant(0.3)), arm.t);
    arm.step();
  }
  arm.guard.stop("e-stop");
  EXPECT_EQ(arm.guard.stopReason(), "e-stop");
  const double start = arm.t;
  while (arm.step().cwiseAbs().maxCoeff() > 0.0) ASSERT_LT(arm.t - start, 0.1);
  EXPECT_TRUE(arm.guard.braking());
  EXPECT_THROW(VelocityCommandGuard(pandaLimits(), 0.0), std::invalid_argument);
  EXPECT_THROW(VelocityCommandGuard(pandaLimits(), std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
}

}  // namespace
