// planner_node: the iLQR motion planner of the rt machine behind /fruitpack/plan_trajectory.
#include <dynamic_reconfigure/server.h>
#include <fruitpack_motion/PlannerConfig.h>
#include <fruitpack_msgs/PlanTrajectory.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <tf2_ros/transform_listener.h>

#include <mutex>

#include "fruitpack/motion_planner.hpp"
#include "fruitpack/workcell.hpp"
#include "ros_conversions.hpp"

namespace {

using fruitpack::MotionPlan;
using fruitpack::MotionPlanner;

class PlannerNode {
 public:
  PlannerNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    std::string urdf;
    if (!nh.getParam("/robot_description", urdf)) throw std::runtime_error("/robot_description is not set");
    const fruitpack::WorkcellGeometry workcell = fruitpack_ros::loadWorkcell(nh, "/fruitpack/workcell");
    fruitpack::MotionOptions options = fruitpack_ros::loadMotionOptions(nh, "/fruitpack/motion");
    options.clearance_height =
        workcell.crate_floor + workcell.crate_inner_size.z() + nh.param("/fruitpack/motion/clearance_above_rim", 0.04);
    tf2_ros::Buffer buffer;
    tf2_ros::TransformListener listener(buffer);
    const std::string camera = pnh.param<std::string>("camera_frame", "camera_color_optical_frame");
    const auto tcp_to_camera = fruitpack_ros::toEigen(
        buffer.lookupTransform("panda_hand_tcp", camera, ros::Time(0), ros::Duration(pnh.param("tf_timeout", 30.0))));
    planner_ = std::make_unique<MotionPlanner>(urdf, tcp_to_camera, fruitpack::workcellBoxes(workcell), options);
    joints_ =
        nh.subscribe<sensor_msgs::JointState>("/joint_states", 1, [this](const sensor_msgs::JointStateConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          latest_ = m;
        });
    // dynamic_reconfigure starts from the private parameters: fruitpack.yaml's unless set.
    const auto& o = planner_->options();
    const std::vector<std::pair<std::string, int>> knots{
        {"grasp_pre_grasp_knot", o.grasp_horizon[0]}, {"grasp_knot", o.grasp_horizon[1]},
        {"dispose_lift_knot", o.dispose_horizon[0]},  {"dispose_pre_dispose_knot", o.dispose_horizon[1]},
        {"dispose_knot", o.dispose_horizon[2]},       {"escape_knots", o.escape_knots},
        {"return_retreat_knot", o.return_horizon[0]}, {"return_knot", o.return_horizon[1]},
        {"viewpoint_knot", o.viewpoint_horizon}};
    for (const auto& [name, value] : knots) {
      if (!pnh.hasParam(name)) pnh.setParam(name, value);
    }
    if (!pnh.hasParam("feasibility_threshold")) pnh.setParam("feasibility_threshold", o.feasibility_threshold);
    if (!pnh.hasParam("straight_segments")) pnh.setParam("straight_segments", o.straight_segments);
    if (!pnh.hasParam("line_tolerance")) pnh.setParam("line_tolerance", o.line_tolerance);
    if (!pnh.hasParam("carried_radius")) pnh.setParam("carried_radius", o.carried_radius);
    if (!pnh.hasParam("retime")) pnh.setParam("retime", o.retime);
    if (!pnh.hasParam("retime_velocity_fraction")) pnh.setParam("retime_velocity_fraction", o.retime_velocity_fraction);
    if (!pnh.hasParam("retime_tcp_speed")) pnh.setParam("retime_tcp_speed", o.retime_tcp_speed);
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<fruitpack_motion::PlannerConfig>>(pnh);
    reconfigure_->setCallback([this](fruitpack_motion::PlannerConfig& c, uint32_t) { onConfig(c); });
    service_ = nh.advertiseService("/fruitpack/plan_trajectory", &PlannerNode::plan, this);
    ROS_INFO("planner: ready (%zu workcell boxes, clearance %.3f m)", fruitpack::workcellBoxes(workcell).size(),
             options.clearance_height);
  }

 private:
  void onConfig(fruitpack_motion::PlannerConfig& c) {
    std::lock_guard<std::mutex> planning(planning_);
    fruitpack::MotionOptions o = planner_->options();
    o.grasp_horizon = {c.grasp_pre_grasp_knot, c.grasp_knot};
    o.dispose_horizon = {c.dispose_lift_knot, c.dispose_pre_dispose_knot, c.dispose_knot};
    o.return_horizon = {c.return_retreat_knot, c.return_knot};
    o.viewpoint_horizon = c.viewpoint_knot;
    o.feasibility_threshold = c.feasibility_threshold;
    o.escape_knots = c.escape_knots;
    o.straight_segments = c.straight_segments;
    o.line_tolerance = c.line_tolerance;
    o.carried_radius = c.carried_radius;
    o.retime = c.retime;
    o.retime_velocity_fraction = c.retime_velocity_fraction;
    o.retime_tcp_speed = c.retime_tcp_speed;
    const std::string why = planner_->setOptions(o);
    if (!why.empty()) {
      ROS_ERROR("planner: reconfiguration refused (%s); the previous values stay", why.c_str());
      const auto& old = planner_->options();  // show what is in force
      c.grasp_pre_grasp_knot = old.grasp_horizon[0];
      c.grasp_knot = old.grasp_horizon[1];
      c.dispose_lift_knot = old.dispose_horizon[0];
      c.dispose_pre_dispose_knot = old.dispose_horizon[1];
      c.dispose_knot = old.dispose_horizon[2];
      c.return_retreat_knot = old.return_horizon[0];
      c.return_knot = old.return_horizon[1];
      c.viewpoint_knot = old.viewpoint_horizon;
      c.feasibility_threshold = old.feasibility_threshold;
      c.escape_knots = old.escape_knots;
      c.straight_segments = old.straight_segments;
      c.line_tolerance = old.line_tolerance;
      c.carried_radius = old.carried_radius;
      c.retime = old.retime;
      c.retime_velocity_fraction = old.retime_velocity_fraction;
      c.retime_tcp_speed = old.retime_tcp_speed;
      return;
    }
    ROS_INFO(
        "planner: grasp horizon [%d, %d], dispose [%d, %d, %d], return [%d, %d], viewpoint %d, "
        "feasibility %.4f m, escape %d knots, straight segments %s (%.4f m), carried radius %.3f m, "
        "retime %s (%.2f of the velocity limits, %.2f m/s)",
        o.grasp_horizon[0], o.grasp_horizon[1], o.dispose_horizon[0], o.dispose_horizon[1], o.dispose_horizon[2],
        o.return_horizon[0], o.return_horizon[1], o.viewpoint_horizon, o.feasibility_threshold, o.escape_knots,
        o.straight_segments ? "on" : "off", o.line_tolerance, o.carried_radius, o.retime ? "on" : "off",
        o.retime_velocity_fraction, o.retime_tcp_speed);
  }

  bool plan(fruitpack_msgs::PlanTrajectory::Request& req, fruitpack_msgs::PlanTrajectory::Response& res) {
    fruitpack::JointVector q0;
    std::string why;
    if (!req.current_joints.empty()) {
      if (!fruitpack_ros::toJoints(req.current_joints, q0, why)) return refuse(res, why);
    } else {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!latest_) return refuse(res, "no /joint_states received yet and no current_joints given");
      if (!fruitpack_ros::armJoints(*latest_, planner_->kinematics().jointNames(), q0, why)) return refuse(res, why);
    }
    std::vector<Eigen::Isometry3d> targets;
    for (const auto& pose : req.targets) {
      Eigen::Isometry3d t;
      if (!fruitpack_ros::toEigen(pose, t)) return refuse(res, "a target pose is not finite or its quaternion is zero");
      targets.push_back(t);
    }
    const std::size_t needed = (req.type == req.VIEWPOINT || req.type == req.GRASP) ? 1 : 2;
    if (req.type > req.PUSH) return refuse(res, "unknown trajectory type " + std::to_string(req.type));
    if (targets.size() != needed) {
      return refuse(res, "trajectory type " + std::to_string(req.type) + " needs " + std::to_string(needed) +
                             " target poses, got " + std::to_string(targets.size()));
    }
    MotionPlan p;
    std::lock_guard<std::mutex> planning(planning_);  // the planner's KDL solvers keep scratch state
    switch (req.type) {
      case fruitpack_msgs::PlanTrajectory::Request::VIEWPOINT:
        p = planner_->viewpoint(q0, targets[0]);
        break;
      case fruitpack_msgs::PlanTrajectory::Request::GRASP:
        p = planner_->grasp(q0, targets[0], req.gripper_opening);
        break;
      case fruitpack_msgs::PlanTrajectory::Request::DISPOSE:
        p = planner_->dispose(q0, targets[0], targets[1], req.gripper_opening);
        break;
      case fruitpack_msgs::PlanTrajectory::Request::RETURN:
        p = planner_->returnToView(q0, targets[0], targets[1]);
        break;
      default:
        p = planner_->push(q0, targets[0], targets[1]);
    }
    res.success = p.ilqr.reason != fruitpack::StopReason::InvalidInput;
    res.feasible = p.feasible;
    res.reached = p.reached;
    res.reason = p.reason;
    res.plan = fruitpack_ros::toMsg(p.ilqr, p.dt > 0.0 ? p.dt : planner_->options().dt);
    const bool has_descent = req.type == req.GRASP || req.type == req.DISPOSE;
    res.descent_knot = has_descent && p.keypoint_steps.size() >= 2 ? p.keypoint_steps[p.keypoint_steps.size() - 2] : 0;
    res.final_position_error = p.ilqr.position_error;
    res.final_orientation_error = p.ilqr.orientation_error;
    res.solve_time_ms = p.ilqr.solve_time_ms;
    res.iterations = p.ilqr.iterations;
    ROS_INFO("planner: %s plan %s in %.1f ms (error %.2f mm)%s%s", fruitpack::toString(p.type).c_str(),
             p.feasible ? "feasible" : "INFEASIBLE", p.ilqr.solve_time_ms, 1000.0 * p.ilqr.position_error,
             p.reason.empty() ? "" : ": ", p.reason.c_str());
    return true;
  }

  static bool refuse(fruitpack_msgs::PlanTrajectory::Response& res, const std::string& why) {
    res.success = false;
    res.feasible = false;
    res.reason = why;
    ROS_WARN("planner: request refused: %s", why.c_str());
    return true;
  }

  std::unique_ptr<MotionPlanner> planner_;
  std::unique_ptr<dynamic_reconfigure::Server<fruitpack_motion::PlannerConfig>> reconfigure_;
  ros::Subscriber joints_;
  ros::ServiceServer service_;
  std::mutex mutex_, planning_;
  sensor_msgs::JointStateConstPtr latest_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "planner");
  ros::NodeHandle nh, pnh("~");
  try {
    PlannerNode node(nh, pnh);
    ros::AsyncSpinner spinner(2);
    spinner.start();
    ros::waitForShutdown();
  } catch (const std::exception& e) {
    ROS_FATAL("planner: %s", e.what());
    return 1;
  }
  return 0;
}
