#pragma once
// Franka Panda limits (the "Panda" table of Franka's docs, as in panda_kinematics.yaml):
// fixture data for the controller's gtest and its benchmark, which run without the YAML.
#include "fruitpack/joint_velocity_controller.hpp"

namespace fruitpack::testing {

inline ControllerLimits pandaLimits() {
  ControllerLimits l;
  l.position_min << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973;
  l.position_max << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973;
  l.velocity_max << 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61;
  l.acceleration_max << 15, 7.5, 10, 12.5, 15, 20, 20;
  l.jerk_max << 7500, 3750, 5000, 6250, 7500, 10000, 10000;
  return l;
}

}  // namespace fruitpack::testing
