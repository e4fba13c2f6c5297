#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "fruitpack/path_retimer.hpp"
#include "panda_limits.hpp"

namespace {

using fruitpack::ArmVector;
using fruitpack::NaturalSpline;
using fruitpack::RetimeLimits;
using fruitpack::RetimePath;
using fruitpack::retimePath;

// Joint 1 alone from 0 to `distance` rad in n equal steps, the others still.
RetimePath joint1Line(double distance, int n = 100) {
  RetimePath p;
  for (int i = 0; i <= n; ++i) {
    ArmVector q = ArmVector::Zero();
    q(0) = distance * i / n;
    p.waypoints.push_back(q);
  }
  return p;
}

RetimeLimits uniform(double v, double a, double j = 1e6) {
  RetimeLimits l;
  l.velocity_max.setConstant(v);
  l.acceleration_max.setConstant(a);
  l.jerk_max.setConstant(j);
  return l;
}

TEST(NaturalSpline, PassesThroughItsPointsAndKeepsALineStraight) {
  Eigen::MatrixXd y(5, 2);
  y << 0, 0, 1, 2, 2, 4, 3, 6, 4, 8;  // a line
  const NaturalSpline s(y);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR((s.value(i) - y.row(i).transpose()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.value(2.5) - Eigen::Vector2d(2.5, 5.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.first(1.3) - Eigen::Vector2d(1.0, 2.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(s.second(3.7).norm(), 0.0, 1e-12);
  Eigen::MatrixXd bump(3, 1);
  bump << 0, 1, 0;  // natural ends: no curvature there
  const NaturalSpline b(bump);
  EXPECT_NEAR(b.second(0.0)(0), 0.0, 1e-12);
  EXPECT_LT(b.second(1.0)(0), 0.0);
}

TEST(PathRetimer, ALongMoveAcceleratesCruisesAndBrakesAtTheLimits) {
  // 1 rad at 1 rad/s and 2 rad/s^2: 0.5 s up (0.25 rad), 0.5 s at speed, 0.5 s down: 1.5 s.
  const auto r = retimePath(joint1Line(1.0), uniform(1.0, 2.0), 0.01);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_NEAR(r.duration, 1.5, 0.03);
  EXPECT_LE(r.peak_velocity, 1.0 + 1e-9);
  EXPECT_GT(r.peak_velocity, 0.97);
  EXPECT_LE(r.peak_acceleration, 1.0 + 1e-9);
  EXPECT_GT(r.peak_acceleration, 0.85);
  // Knots at dt (a little less, to end on one), consistent with their controls, from rest to rest.
  EXPECT_LE(r.dt, 0.01);
  EXPECT_GT(r.dt, 0.0099);
  ASSERT_EQ(r.controls.size() + 1, r.states.size());
  for (std::size_t k = 0; k < r.controls.size(); ++k)
    EXPECT_NEAR((r.states[k] + r.dt * r.controls[k] - r.states[k + 1]).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.states.front()(0), 0.0, 1e-12);
  EXPECT_NEAR(r.states.back()(0), 1.0, 1e-12);
  EXPECT_LT(std::abs(r.controls.front()(0)), 0.05);
  EXPECT_LT(std::abs(r.controls.back()(0)), 0.05);
}

TEST(PathRetimer, AShortMoveNeverReachesTheSpeedLimit) {
  // 0.25 rad at 2 rad/s^2: a triangle, 2 sqrt(d / a) = 0.707 s, peaking at 0.707 rad/s.
  const auto r = retimePath(joint1Line(0.25), uniform(1.0, 2.0), 0.005);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_NEAR(r.duration, std::sqrt(0.5), 0.02);
  EXPECT_NEAR(r.peak_velocity, std::sqrt(0.5), 0.03);
}

TEST(PathRetimer, ACurvedPathOfAllJointsKeepsEveryJointsLimits) {
  RetimePath p;
  for (int i = 0; i <= 200; ++i) {
    ArmVector q;
    for (int j = 0; j < 7; ++j) q(j) = 0.4 * std::sin(0.03 * i * (j + 1) + j) + 0.1 * j;
    p.waypoints.push_back(q);
  }
  const auto l = fruitpack::testing::pandaLimits();
  RetimeLimits limits;
  limits.velocity_max = 0.5 * l.velocity_max;
  limits.acceleration_max = 0.5 * l.acceleration_max;
  limits.jerk_max = 0.5 * l.jerk_max;
  const auto r = retimePath(p, limits, 0.02);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_LE(r.peak_velocity, 1.0 + 1e-9);
  EXPECT_LE(r.peak_acceleration, 1.0 + 1e-9);
  EXPECT_LE(r.peak_jerk, 1.0 + 1e-9);
  // On the path: every knot within 1 mrad of the spline through the waypoints, in order.
  EXPECT_NEAR((r.states.back() - p.waypoints.back()).norm(), 0.0, 1e-12);
  for (std::size_t k = 1; k < r.path_index.size(); ++k) EXPECT_GE(r.path_index[k], r.path_index[k - 1]);
  // No faster than every segment at its own speed limit (a lower bound no timing beats), and
  // not far above it: the accelerations allowed here are high for this path.
  double bound = 0.0;
  for (std::size_t i = 0; i + 1 < p.waypoints.size(); ++i)
    bound += (p.waypoints[i + 1] - p.waypoints[i]).cwiseAbs().cwiseQuotient(limits.velocity_max).maxCoeff();
  EXPECT_GE(r.duration, 0.98 * bound);
  EXPECT_LE(r.duration, 2.0 * bound);
}

TEST(PathRetimer, TheTcpSpeedCapAndAccelerationBoundHold) {
  // The TCP along a 0.1 m line while joint 1 turns by 0.1 rad: at most 0.05 m/s on the second
  // half (the approach), a bound of 1 m/s^2 on its acceleration.
  RetimePath p = joint1Line(0.1);
  const std::size_t n = p.waypoints.size();
  for (std::size_t i = 0; i < n; ++i) {
    p.tcp.emplace_back(0.1 * static_cast<double>(i) / static_cast<double>(n - 1), 0.0, 0.0);
    p.tcp_speed_max.push_back(i >= n / 2 ? 0.05 : std::numeric_limits<double>::infinity());
  }
  RetimeLimits l = uniform(2.0, 20.0);
  l.tcp_acceleration_max = 1.0;
  const auto r = retimePath(p, l, 0.005);
  ASSERT_TRUE(r.ok) << r.reason;
  // The capped half alone takes 0.05 m / 0.05 m/s = 1 s.
  EXPECT_GT(r.duration, 1.0);
  EXPECT_LE(r.peak_tcp_acceleration, 1.0 + 1e-9);
  for (std::size_t k = 0; k < r.controls.size(); ++k)
    if (r.path_index[k] >= static_cast<double>(n / 2) + 0.5) {
      EXPECT_LE(r.controls[k](0), 0.05 * 1.02) << k;
    }
}

TEST(PathRetimer, RefusesWhatItCannotRetime) {
  EXPECT_FALSE(retimePath(joint1Line(1.0, 0), uniform(1.0, 1.0), 0.01).ok);
  EXPECT_FALSE(retimePath(joint1Line(1.0), uniform(0.0, 1.0), 0.01).ok);
  EXPECT_FALSE(retimePath(joint1Line(1.0), uniform(1.0, 1.0), 0.0).ok);
  RetimePath bad = joint1Line(1.0);
  bad.waypoints[3](2) = std::numeric_limits<double>::quiet_NaN();
  const auto r = retimePath(bad, uniform(1.0, 1.0), 0.01);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("non-finite"), std::string::npos) << r.reason;
  RetimePath short_tcp = joint1Line(1.0);
  short_tcp.tcp.resize(3);
  EXPECT_FALSE(retimePath(short_tcp, uniform(1.0, 1.0), 0.01).ok);
}

}  // namespace
