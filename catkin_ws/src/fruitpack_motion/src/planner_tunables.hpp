// The planner's dynamic_reconfigure parameters (cfg/Planner.cfg) and the MotionOptions fields
// they set: one row each, read for the private parameters' defaults, the mapping of a new
// configuration onto the options and the rollback of a refused one.
#pragma once

#include <fruitpack_motion/PlannerConfig.h>

#include <string>
#include <vector>

#include "fruitpack/motion_planner.hpp"

namespace fruitpack_ros {

template <typename T>
struct PlannerTunable {
  const char* name;                                 // Planner.cfg's name, a private parameter
  T fruitpack_motion::PlannerConfig::*config;       // its place in the configuration
  T& (*option)(fruitpack::MotionOptions& options);  // the options' field it sets
};

using PlannerConfig = fruitpack_motion::PlannerConfig;
using MotionOptions = fruitpack::MotionOptions;

inline const std::vector<PlannerTunable<int>>& intTunables() {
  static const std::vector<PlannerTunable<int>> rows{
      {"grasp_pre_grasp_knot", &PlannerConfig::grasp_pre_grasp_knot,
       [](MotionOptions& o) -> int& { return o.grasp_horizon.at(0); }},
      {"grasp_knot", &PlannerConfig::grasp_knot, [](MotionOptions& o) -> int& { return o.grasp_horizon.at(1); }},
      {"dispose_lift_knot", &PlannerConfig::dispose_lift_knot,
       [](MotionOptions& o) -> int& { return o.dispose_horizon.at(0); }},
      {"dispose_pre_dispose_knot", &PlannerConfig::dispose_pre_dispose_knot,
       [](MotionOptions& o) -> int& { return o.dispose_horizon.at(1); }},
      {"dispose_knot", &PlannerConfig::dispose_knot, [](MotionOptions& o) -> int& { return o.dispose_horizon.at(2); }},
      {"return_retreat_knot", &PlannerConfig::return_retreat_knot,
       [](MotionOptions& o) -> int& { return o.return_horizon.at(0); }},
      {"return_knot", &PlannerConfig::return_knot, [](MotionOptions& o) -> int& { return o.return_horizon.at(1); }},
      {"viewpoint_knot", &PlannerConfig::viewpoint_knot, [](MotionOptions& o) -> int& { return o.viewpoint_horizon; }},
      {"escape_knots", &PlannerConfig::escape_knots, [](MotionOptions& o) -> int& { return o.escape_knots; }},
  };
  return rows;
}

inline const std::vector<PlannerTunable<double>>& doubleTunables() {
  static const std::vector<PlannerTunable<double>> rows{
      {"feasibility_threshold", &PlannerConfig::feasibility_threshold,
       [](MotionOptions& o) -> double& { return o.feasibility_threshold; }},
      {"line_tolerance", &PlannerConfig::line_tolerance, [](MotionOptions& o) -> double& { return o.line_tolerance; }},
      {"carried_radius", &PlannerConfig::carried_radius, [](MotionOptions& o) -> double& { return o.carried_radius; }},
      {"limit_fraction", &PlannerConfig::limit_fraction, [](MotionOptions& o) -> double& { return o.limit_fraction; }},
      {"smoothness_weight", &PlannerConfig::smoothness_weight,
       [](MotionOptions& o) -> double& { return o.smoothness_weight; }},
      {"retime_tcp_speed", &PlannerConfig::retime_tcp_speed,
       [](MotionOptions& o) -> double& { return o.retime_tcp_speed; }},
      {"approach_speed", &PlannerConfig::approach_speed, [](MotionOptions& o) -> double& { return o.approach_speed; }},
  };
  return rows;
}

inline const std::vector<PlannerTunable<bool>>& boolTunables() {
  static const std::vector<PlannerTunable<bool>> rows{
      {"straight_segments", &PlannerConfig::straight_segments,
       [](MotionOptions& o) -> bool& { return o.straight_segments; }},
      {"retime", &PlannerConfig::retime, [](MotionOptions& o) -> bool& { return o.retime; }},
  };
  return rows;
}

// `visit(row)` for every row, whatever its type.
template <typename Visitor>
void forEachPlannerTunable(Visitor&& visit) {
  for (const auto& row : intTunables()) visit(row);
  for (const auto& row : doubleTunables()) visit(row);
  for (const auto& row : boolTunables()) visit(row);
}

// The options with the configuration's values.
inline MotionOptions applyTunables(MotionOptions options, const PlannerConfig& config) {
  forEachPlannerTunable([&](const auto& row) { row.option(options) = config.*(row.config); });
  return options;
}

// The configuration showing the options' values.
inline void showTunables(MotionOptions options, PlannerConfig& config) {
  forEachPlannerTunable([&](const auto& row) { config.*(row.config) = row.option(options); });
}

// "name value, ..." of the options' tunable fields, for the log.
inline std::string describeTunables(MotionOptions options) {
  std::string out;
  forEachPlannerTunable([&](const auto& row) {
    if (!out.empty()) out += ", ";
    out += std::string(row.name) + " " + std::to_string(row.option(options));
  });
  return out;
}

}  // namespace fruitpack_ros
