#include "fruitpack/motion_planner.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace fruitpack {

std::string toString(TrajectoryType type) {
  switch (type) {
    case TrajectoryType::Viewpoint:
      return "viewpoint";
    case TrajectoryType::Grasp:
      return "grasp";
    case TrajectoryType::Dispose:
      return "dispose";
    case TrajectoryType::Return:
      return "return";
  }
  return "unknown";
}

namespace {
IlqrOptions withDt(IlqrOptions o, double dt) {
  o.dt = dt;
  return o;
}
}  // namespace

MotionPlanner::MotionPlanner(const std::string& urdf_xml, const Eigen::Isometry3d& tcp_to_camera,
                             std::vector<WorldBox> world, MotionOptions options, IlqrOptions ilqr)
    : kinematics_(urdf_xml, "panda_link0", "panda_hand_tcp"),
      tcp_to_camera_(tcp_to_camera),
      collision_(urdf_xml, std::move(world)),
      options_(std::move(options)),
      planner_(kinematics_, kinematics_.velocityLimits(), withDt(ilqr, options_.dt)) {
  const std::string why = checkOptions(options_);
  if (!why.empty()) throw std::invalid_argument(why);
}

std::string MotionPlanner::checkOptions(const MotionOptions& o) {
  if (o.grasp_horizon.size() != 2 || o.dispose_horizon.size() != 3 || o.return_horizon.size() != 2) {
    return "horizons: grasp needs 2 knots, dispose 3, return 2";
  }
  for (const auto* h : {&o.grasp_horizon, &o.dispose_horizon, &o.return_horizon}) {
    for (std::size_t k = 0; k < h->size(); ++k) {
      if ((*h)[k] < 1 || (k > 0 && (*h)[k] <= (*h)[k - 1])) return "horizon knots must be positive and increasing";
    }
  }
  if (o.viewpoint_horizon < 1) return "the viewpoint horizon must be positive";
  if (!(o.feasibility_threshold > 0.0) || !std::isfinite(o.feasibility_threshold)) {
    return "the feasibility threshold must be positive";
  }
  if (o.escape_knots < 0) return "escape_knots must not be negative";
  return "";
}

std::string MotionPlanner::setOptions(const MotionOptions& options) {
  std::string why = checkOptions(options);
  if (!why.empty()) return why;
  if (options.dt != options_.dt) return "dt is fixed when the planner is built";
  options_ = options;
  return "";
}

Eigen::Isometry3d MotionPlanner::backOff(const Eigen::Isometry3d& pose) const {
  const Eigen::Vector3d approach = pose.linear().col(2);
  double distance = options_.z_offset;
  const double rise = -approach.z();  // height gained per metre backed off
  if (rise > 0.1) distance = std::max(distance, (options_.clearance_height - pose.translation().z()) / rise);
  Eigen::Isometry3d out = pose;
  out.translation() -= distance * approach;
  return out;
}

PoseKeypoint MotionPlanner::via(int step, const Eigen::Isometry3d& target) const {
  PoseKeypoint kp;
  kp.step = step;
  kp.target = target;
  kp.position_weight = options_.via_position_weight;
  kp.orientation_weight = options_.via_orientation_weight;
  return kp;
}

PoseKeypoint MotionPlanner::goal(int step, const Eigen::Isometry3d& target) const {
  PoseKeypoint kp = via(step, target);
  kp.position_weight = options_.goal_position_weight;
  kp.orientation_weight = options_.goal_orientation_weight;
  return kp;
}

MotionPlan MotionPlanner::run(TrajectoryType type, const JointVector& q0, int horizon,
                              std::vector<PoseKeypoint> keypoints) const {
  MotionPlan plan;
  plan.type = type;
  for (const auto& kp : keypoints) plan.keypoint_steps.push_back(kp.step);
  plan.ilqr = planner_.plan(q0, horizon, keypoints);
  if (plan.ilqr.reason == StopReason::InvalidInput) {
    plan.reason = plan.ilqr.message;
    return plan;
  }
  if (plan.ilqr.states.empty() || !(plan.ilqr.position_error < options_.feasibility_threshold)) {
    std::ostringstream s;
    s << "final position error " << plan.ilqr.position_error * 1000.0 << " mm exceeds "
      << options_.feasibility_threshold * 1000.0 << " mm";
    plan.reason = s.str();
    return plan;
  }
  std::vector<JointVector> knots(plan.ilqr.states.begin(), plan.ilqr.states.end());
  plan.collision = collision_.checkPath(knots, options_.collision_substeps, options_.gripper_opening,
                                        options_.escape_knots);
  if (plan.collision) {
    std::ostringstream s;
    s << plan.collision->link << " hits " << plan.collision->obstacle << " at knot " << plan.collision->knot;
    plan.reason = s.str();
    return plan;
  }
  plan.feasible = true;
  return plan;
}

MotionPlan MotionPlanner::viewpoint(const JointVector& q0, const Eigen::Isometry3d& camera_pose) const {
  PoseKeypoint kp = goal(options_.viewpoint_horizon, camera_pose);
  kp.orientation_weight = options_.viewpoint_orientation_weight;
  kp.tool = tcp_to_camera_;
  return run(TrajectoryType::Viewpoint, q0, options_.viewpoint_horizon, {kp});
}

MotionPlan MotionPlanner::grasp(const JointVector& q0, const Eigen::Isometry3d& grasp_pose) const {
  const auto& h = options_.grasp_horizon;
  return run(TrajectoryType::Grasp, q0, h[1], {via(h[0], backOff(grasp_pose)), goal(h[1], grasp_pose)});
}

MotionPlan MotionPlanner::dispose(const JointVector& q0, const Eigen::Isometry3d& grasp_pose,
                                  const Eigen::Isometry3d& cell_pose) const {
  const auto& h = options_.dispose_horizon;
  return run(TrajectoryType::Dispose, q0, h[2],
             {via(h[0], backOff(grasp_pose)), via(h[1], backOff(cell_pose)), goal(h[2], cell_pose)});
}

MotionPlan MotionPlanner::returnToView(const JointVector& q0, const Eigen::Isometry3d& cell_pose,
                                       const Eigen::Isometry3d& camera_pose) const {
  const auto& h = options_.return_horizon;
  PoseKeypoint view = goal(h[1], camera_pose);
  view.orientation_weight = options_.viewpoint_orientation_weight;
  view.tool = tcp_to_camera_;
  return run(TrajectoryType::Return, q0, h[1], {via(h[0], backOff(cell_pose)), view});
}

}  // namespace fruitpack
