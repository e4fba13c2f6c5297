#include <gtest/gtest.h>

#include <limits>

#include "fruitpack/contact_guard.hpp"

namespace {

using fruitpack::ContactGuard;
using fruitpack::Wrench;

Wrench force(double fx, double fy, double fz) { return (Wrench() << fx, fy, fz, 0.0, 0.0, 0.0).finished(); }

TEST(ContactGuard, DisarmedNeverStops) {
  ContactGuard g;
  EXPECT_EQ(g.check(1.0), "");  // no estimate, but no guard either
  g.observe(force(0, 0, 50), 1.0);
  EXPECT_EQ(g.check(1.0), "");
  EXPECT_FALSE(g.tripped());
}

TEST(ContactGuard, StopsOnTheForceMagnitudeNotOneAxis) {
  ContactGuard g;
  ASSERT_EQ(g.arm(10.0), "");
  g.observe(force(6, 6, 6), 0.0);  // 10.4 N, no axis over 10
  const std::string why = g.check(0.001);
  EXPECT_NE(why.find("contact: external force 10.4 N over 10.0"), std::string::npos) << why;
  EXPECT_TRUE(g.tripped());
  EXPECT_NEAR(g.lastForce(), 10.392, 1e-3);
  g.observe(force(0, 0, 3), 0.002);  // the hand backs off: the trip's force is kept
  EXPECT_NEAR(g.tripForce(), 10.392, 1e-3);
  EXPECT_NEAR(g.lastForce(), 3.0, 1e-9);
}

TEST(ContactGuard, LetsALightTouchAndTorqueGoOn) {
  ContactGuard g;
  ASSERT_EQ(g.arm(10.0), "");
  Wrench w = force(0, 0, -2.0);  // a held apple's weight
  w.tail<3>() << 3.0, 3.0, 3.0;  // torque is not force
  g.observe(w, 0.0);
  EXPECT_EQ(g.check(0.005), "");
  EXPECT_FALSE(g.tripped());
}

TEST(ContactGuard, AStaleOrMissingEstimateStopsAnArmedGuard) {
  ContactGuard g(0.02);
  ASSERT_EQ(g.arm(10.0), "");
  EXPECT_NE(g.check(0.0).find("no external wrench estimate"), std::string::npos);
  g.observe(force(0, 0, 1), 1.0);
  EXPECT_EQ(g.check(1.019), "");
  EXPECT_NE(g.check(1.025).find("25 ms old"), std::string::npos);
  EXPECT_FALSE(g.tripped());  // not a contact
}

TEST(ContactGuard, DropsNonFiniteEstimatesAndRefusesBadLimits) {
  ContactGuard g;
  ASSERT_EQ(g.arm(10.0), "");
  g.observe(force(0, 0, 1), 0.0);
  g.observe(force(std::numeric_limits<double>::quiet_NaN(), 0, 50), 0.001);
  EXPECT_EQ(g.check(0.002), "");  // the NaN estimate was dropped, the last good one holds
  EXPECT_NE(g.arm(-1.0), "");
  EXPECT_NE(g.arm(std::numeric_limits<double>::infinity()), "");
  EXPECT_THROW(ContactGuard(0.0), std::invalid_argument);
}

TEST(ContactGuard, ArmingAgainClearsTheTrip) {
  ContactGuard g;
  ASSERT_EQ(g.arm(5.0), "");
  g.observe(force(0, 0, 8), 0.0);
  EXPECT_NE(g.check(0.0), "");
  ASSERT_EQ(g.arm(10.0), "");
  EXPECT_FALSE(g.tripped());
  EXPECT_EQ(g.check(0.0), "");
  g.disarm();
  EXPECT_FALSE(g.armed());
}

}  // namespace
