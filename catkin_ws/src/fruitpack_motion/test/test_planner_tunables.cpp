// The planner's table of tunables (planner_tunables.hpp) against Planner.cfg: every parameter
// of the configuration has one row, each row sets a field of its own, and a configuration
// applied then shown comes back unchanged.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "../src/planner_tunables.hpp"

namespace {

using fruitpack_ros::forEachPlannerTunable;
using fruitpack_ros::PlannerConfig;

std::set<std::string> rowNames() {
  std::set<std::string> names;
  forEachPlannerTunable([&](const auto& row) { EXPECT_TRUE(names.insert(row.name).second) << row.name; });
  return names;
}

TEST(PlannerTunables, EveryConfigurationParameterHasOneRow) {
  std::set<std::string> cfg;
  for (const auto& d : PlannerConfig::__getParamDescriptions__()) cfg.insert(d->name);
  EXPECT_EQ(rowNames(), cfg);
}

// Distinct values in every parameter, within Planner.cfg's bounds.
PlannerConfig distinctConfig() {
  PlannerConfig c = PlannerConfig::__getDefault__();
  int k = 0;
  for (const auto& row : fruitpack_ros::intTunables()) c.*(row.config) = 11 + 7 * k++;
  for (const auto& row : fruitpack_ros::doubleTunables()) c.*(row.config) = 0.01 + 0.005 * k++;
  for (const auto& row : fruitpack_ros::boolTunables()) c.*(row.config) = !(c.*(row.config));
  return c;
}

TEST(PlannerTunables, AppliedThenShownComesBackAndEachRowSetsItsOwnField) {
  const PlannerConfig set = distinctConfig();
  const fruitpack::MotionOptions o = fruitpack_ros::applyTunables(fruitpack::MotionOptions{}, set);
  EXPECT_EQ(o.grasp_horizon[1], set.grasp_knot);
  EXPECT_EQ(o.dispose_horizon[0], set.dispose_lift_knot);
  EXPECT_EQ(o.return_horizon[0], set.return_retreat_knot);
  EXPECT_DOUBLE_EQ(o.carried_radius, set.carried_radius);
  EXPECT_EQ(o.retime, set.retime);
  PlannerConfig shown = PlannerConfig::__getDefault__();
  fruitpack_ros::showTunables(o, shown);
  forEachPlannerTunable([&](const auto& row) { EXPECT_EQ(shown.*(row.config), set.*(row.config)) << row.name; });
}

TEST(PlannerTunables, FieldsNotInTheTableStay) {
  fruitpack::MotionOptions start;
  start.dt = 0.04;
  start.z_offset = 0.12;
  start.push_horizon = {10, 20, 30};
  const auto o = fruitpack_ros::applyTunables(start, distinctConfig());
  EXPECT_DOUBLE_EQ(o.dt, 0.04);
  EXPECT_DOUBLE_EQ(o.z_offset, 0.12);
  EXPECT_EQ(o.push_horizon, (std::vector<int>{10, 20, 30}));
}

TEST(PlannerTunables, TheLogLineNamesEveryRow) {
  const std::string line = fruitpack_ros::describeTunables(fruitpack::MotionOptions{});
  for (const auto& name : rowNames()) EXPECT_NE(line.find(name + " "), std::string::npos) << name;
}

}  // namespace
