#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "fruitpack/ilqr_planner.hpp"

namespace {

using fruitpack::ArmVector;
using fruitpack::IlqrPlanner;
using fruitpack::IlqrResult;
using fruitpack::PoseKeypoint;
using fruitpack::RobotKinematics;
using fruitpack::StopReason;

constexpr double kPi = 3.14159265358979323846;

class IlqrPlannerTest : public ::testing::Test {
 protected:
  RobotKinematics kin_ = RobotKinematics::fromFile(FRUITPACK_URDF_PATH);
  IlqrPlanner planner_{kin_, kin_.velocityLimits()};
  ArmVector ready_ = (ArmVector() << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4).finished();

  ArmVector randomConfiguration(std::mt19937& rng, double margin) const {
    ArmVector q;
    for (int j = 0; j < 7; ++j) {
      std::uniform_real_distribution<double> u(kin_.lowerLimits()[j] + margin, kin_.upperLimits()[j] - margin);
      q[j] = u(rng);
    }
    return q;
  }

  static bool allFinite(const IlqrResult& r) {
    for (const auto& x : r.states)
      if (!x.allFinite()) return false;
    for (const auto& u : r.controls)
      if (!u.allFinite()) return false;
    for (const auto& k : r.gains)
      if (!k.allFinite()) return false;
    return std::isfinite(r.cost) && std::isfinite(r.position_error) && std::isfinite(r.orientation_error);
  }
};

TEST_F(IlqrPlannerTest, ReachesReachableTargetsWithinOneMillimetreAndHalfADegree) {
  std::mt19937 rng(42);
  int reached = 0;
  const int n = 200;
  for (int i = 0; i < n; ++i) {
    const ArmVector q_goal = randomConfiguration(rng, 0.15);
    PoseKeypoint kp;
    kp.step = 100;
    kp.target = kin_.forward(q_goal);
    const IlqrResult r = planner_.plan(ready_, 100, {kp});
    ASSERT_TRUE(allFinite(r)) << "target " << i;
    if (r.position_error < 1e-3 && r.orientation_error < 0.5 * kPi / 180) ++reached;
  }
  EXPECT_GE(reached, 196) << reached << " of " << n << " reached";
}

TEST_F(IlqrPlannerTest, ReportsUnreachableTargetsAsNotReached) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (int i = 0; i < 20; ++i) {
    PoseKeypoint kp;
    kp.step = 60;
    // 1.2 to 2 m from the base: beyond the Panda's reach of about 0.855 m.
    const double r = 1.2 + 0.04 * i, a = angle(rng);
    kp.target.translation() << r * std::cos(a), r * std::sin(a), 0.3;
    const IlqrResult res = planner_.plan(ready_, 60, {kp});
    ASSERT_TRUE(allFinite(res));
    EXPECT_GT(res.position_error, 1e-3) << "target " << i << " reported reached";
  }
}

TEST_F(IlqrPlannerTest, KeepsJointsAndVelocitiesInsideTheirLimits) {
  std::mt19937 rng(3);
  for (int i = 0; i < 20; ++i) {
    PoseKeypoint kp;
    kp.step = 60;
    kp.target = kin_.forward(randomConfiguration(rng, 0.15));
    const IlqrResult r = planner_.plan(ready_, 60, {kp});
    for (const auto& x : r.states) {
      EXPECT_TRUE((x.array() >= kin_.lowerLimits().array()).all() && (x.array() <= kin_.upperLimits().array()).all());
    }
    for (const auto& u : r.controls) EXPECT_TRUE((u.cwiseAbs().array() <= kin_.velocityLimits().array()).all());
  }
}

TEST_F(IlqrPlannerTest, ViaPointsAreReachedAtTheirKnots) {
  std::mt19937 rng(9);
  std::vector<PoseKeypoint> kps(3);
  const int steps[] = {45, 100, 200};
  for (int i = 0; i < 3; ++i) {
    kps[i].step = steps[i];
    kps[i].target = kin_.forward(randomConfiguration(rng, 0.3));
  }
  const IlqrResult r = planner_.plan(ready_, 200, kps);
  for (const auto& kp : kps) {
    const auto err = planner_.poseError(r.states[kp.step], kp.target);
    EXPECT_LT(err.first, 2e-3) << "via point at knot " << kp.step;
  }
  EXPECT_LT(r.position_error, 1e-3);
}

// The largest change of a joint velocity from one knot to the next, starting and ending at rest.
double largestVelocityStep(const IlqrResult& r) {
  double worst = std::max(r.controls.front().cwiseAbs().maxCoeff(), r.controls.back().cwiseAbs().maxCoeff());
  for (std::size_t t = 1; t < r.controls.size(); ++t) {
    worst = std::max(worst, (r.controls[t] - r.controls[t - 1]).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST_F(IlqrPlannerTest, TheSmoothnessCostRemovesVelocityJumpsAndStillReachesTheTargets) {
  // Without it, the velocities are constant between keypoints and jump at each one (the
  // effort cost alone); with it, they change gradually and the plan starts and ends at rest.
  fruitpack::IlqrOptions smooth;
  smooth.smoothness_weight = 1.0;
  const IlqrPlanner smooth_planner(kin_, kin_.velocityLimits(), smooth);
  std::mt19937 rng(11);
  for (int i = 0; i < 10; ++i) {
    std::vector<PoseKeypoint> kps(2);
    kps[0].step = 40;
    kps[0].target = kin_.forward(randomConfiguration(rng, 0.3));
    kps[1].step = 100;
    kps[1].target = kin_.forward(randomConfiguration(rng, 0.3));
    const IlqrResult jumpy = planner_.plan(ready_, 100, kps), gradual = smooth_planner.plan(ready_, 100, kps);
    ASSERT_TRUE(allFinite(gradual));
    EXPECT_LT(gradual.position_error, 1e-3) << "target " << i;
    EXPECT_LT(smooth_planner.poseError(gradual.states[40], kps[0].target).first, 2e-3) << "via point of target " << i;
    EXPECT_LT(largestVelocityStep(gradual), 0.25 * largestVelocityStep(jumpy))
        << "target " << i << ": " << largestVelocityStep(gradual) << " rad/s against " << largestVelocityStep(jumpy);
  }
}

TEST_F(IlqrPlannerTest, IsDeterministic) {
  PoseKeypoint kp;
  kp.step = 65;
  kp.target = kin_.forward((ArmVector() << 0.3, 0.2, -0.2, -2.0, 0.1, 2.2, 0.5).finished());
  const IlqrResult a = planner_.plan(ready_, 65, {kp});
  const IlqrResult b = planner_.plan(ready_, 65, {kp});
  ASSERT_EQ(a.controls.size(), b.controls.size());
  for (std::size_t t = 0; t < a.controls.size(); ++t) EXPECT_EQ(a.controls[t], b.controls[t]);
  EXPECT_EQ(a.iterations, b.iterations);
}

TEST_F(IlqrPlannerTest, InvalidInputIsReportedNotThrown) {
  PoseKeypoint kp;
  kp.step = 10;
  EXPECT_EQ(planner_.plan(ready_, 5, {kp}).reason, StopReason::InvalidInput);
  EXPECT_EQ(planner_.plan(ready_, 20, {}).reason, StopReason::InvalidInput);
  ArmVector bad = ready_;
  bad[2] = std::nan("");
  EXPECT_EQ(planner_.plan(bad, 20, {kp}).reason, StopReason::InvalidInput);
  kp.target.translation().x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(planner_.plan(ready_, 20, {kp}).reason, StopReason::InvalidInput);
}

}  // namespace
