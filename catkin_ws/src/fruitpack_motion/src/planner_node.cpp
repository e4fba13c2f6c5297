// planner_node: the iLQR motion planner of the rt machine behind /fruitpack/plan_trajectory.
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <fruitpack_motion/PlannerConfig.h>
#include <fruitpack_msgs/PlanTrajectory.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Empty.h>
#include <tf2_ros/transform_listener.h>

#include <atomic>
#include <limits>
#include <mutex>

#include "fruitpack/motion_planner.hpp"
#include "fruitpack/workcell.hpp"
#include "planner_tunables.hpp"
#include "ros_conversions.hpp"

namespace {

using fruitpack::MotionPlan;
using fruitpack::MotionPlanner;

class PlannerNode {
 public:
  PlannerNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    std::string urdf;
    if (!nh.getParam("robot_description", urdf)) throw std::runtime_error("robot_description is not set");
    const fruitpack::WorkcellGeometry workcell = fruitpack_ros::loadWorkcell(nh, "fruitpack/workcell");
    fruitpack::MotionOptions options = fruitpack_ros::loadMotionOptions(nh, "fruitpack/motion");
    double above_rim = 0.0;
    if (!nh.getParam("fruitpack/motion/clearance_above_rim", above_rim)) {
      throw std::runtime_error("fruitpack/motion/clearance_above_rim is not set (fruitpack.yaml)");
    }
    options.clearance_height = fruitpack::clearanceHeight(workcell, above_rim);
    tf2_ros::Buffer buffer;
    tf2_ros::TransformListener listener(buffer);
    const std::string camera = pnh.param<std::string>("camera_frame", "camera_color_optical_frame");
    const auto tcp_to_camera = fruitpack_ros::toEigen(
        buffer.lookupTransform("panda_hand_tcp", camera, ros::Time(0), ros::Duration(pnh.param("tf_timeout", 30.0))));
    // The description's acceleration and jerk limits (panda_kinematics.yaml), for retiming.
    fruitpack::JointDynamicsLimits limits;
    const auto a = fruitpack_ros::requireVector(nh, "fruitpack/robot/acceleration_max", fruitpack::kArmDof);
    const auto j = fruitpack_ros::requireVector(nh, "fruitpack/robot/jerk_max", fruitpack::kArmDof);
    limits.acceleration_max = Eigen::Map<const fruitpack::ArmVector>(a.data());
    limits.jerk_max = Eigen::Map<const fruitpack::ArmVector>(j.data());
    planner_ = std::make_unique<MotionPlanner>(urdf, tcp_to_camera, fruitpack::workcellBoxes(workcell), options,
                                               fruitpack::IlqrOptions{}, limits);
    joints_ =
        nh.subscribe<sensor_msgs::JointState>("joint_states", 1, [this](const sensor_msgs::JointStateConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          latest_ = m;
        });
    // dynamic_reconfigure starts from the private parameters: fruitpack.yaml's unless set.
    fruitpack::MotionOptions start = planner_->options();
    fruitpack_ros::forEachPlannerTunable([&](const auto& row) {
      if (!pnh.hasParam(row.name)) pnh.setParam(row.name, row.option(start));
    });
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<fruitpack_motion::PlannerConfig>>(pnh);
    reconfigure_->setCallback([this](fruitpack_motion::PlannerConfig& c, uint32_t) { onConfig(c); });
    service_ = nh.advertiseService("fruitpack/plan_trajectory", &PlannerNode::plan, this);
    // The workcell's furniture moved (the loop measured a crate put back by hand and set its
    // pose in fruitpack/workcell): the boxes rebuilt from the parameters, the one route.
    workcell_changed_ = nh.subscribe<std_msgs::Empty>(
        "fruitpack/workcell_changed", 1, [this, nh](const std_msgs::EmptyConstPtr&) { reloadWorkcell(nh); });
    // /diagnostics every 0.5 s of wall time: the requests, the feasible share, the last solve time
    diagnostics_.setHardwareID("planner");
    diagnostics_.add("requests", this, &PlannerNode::diagnose);
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) { diagnostics_.force_update(); });
    ROS_INFO("planner: ready (%zu workcell boxes, clearance %.3f m)", fruitpack::workcellBoxes(workcell).size(),
             options.clearance_height);
  }

 private:
  void reloadWorkcell(const ros::NodeHandle& nh) {
    try {
      const fruitpack::WorkcellGeometry g = fruitpack_ros::loadWorkcell(nh, "fruitpack/workcell");
      std::lock_guard<std::mutex> planning(planning_);
      planner_->collisionChecker().setWorld(fruitpack::workcellBoxes(g));
      ROS_INFO("planner: the workcell moved: the crate at (%.4f, %.4f) m, %.2f deg", g.crate_center.x(),
               g.crate_center.y(), g.crate_yaw * 180.0 / M_PI);
    } catch (const std::exception& e) {
      ROS_ERROR("planner: the workcell's new parameters are refused (%s); the boxes in force stay", e.what());
    }
  }

  void onConfig(fruitpack_motion::PlannerConfig& c) {
    std::lock_guard<std::mutex> planning(planning_);
    const fruitpack::MotionOptions o = fruitpack_ros::applyTunables(planner_->options(), c);
    const std::string why = planner_->setOptions(o);
    if (!why.empty()) {
      ROS_ERROR("planner: reconfiguration refused (%s); the previous values stay", why.c_str());
      fruitpack_ros::showTunables(planner_->options(), c);  // show what is in force
      return;
    }
    ROS_INFO("planner: %s", fruitpack_ros::describeTunables(o).c_str());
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
        p = planner_->dispose(
            q0, targets[0], targets[1], req.gripper_opening,
            req.carried_acceleration > 0.0 ? req.carried_acceleration : std::numeric_limits<double>::infinity());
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
    res.retimed = p.retimed;
    res.planned_duration = p.planned_duration;
    ++planned_;
    feasible_ += p.feasible ? 1 : 0;
    last_solve_ms_ = p.ilqr.solve_time_ms;
    ROS_INFO("planner: %s plan %s in %.1f ms (error %.2f mm)%s%s", fruitpack::toString(p.type).c_str(),
             p.feasible ? "feasible" : "INFEASIBLE", p.ilqr.solve_time_ms, 1000.0 * p.ilqr.position_error,
             p.reason.empty() ? "" : ": ", p.reason.c_str());
    if (p.retimed) {
      ROS_INFO("planner: retimed %.2f s -> %.2f s (peaks: velocity %.2f, acceleration %.2f, jerk %.2f of the limits)",
               p.planned_duration, p.dt * static_cast<double>(p.ilqr.controls.size()), p.peak_velocity,
               p.peak_acceleration, p.peak_jerk);
    } else if (!p.retime_note.empty()) {
      ROS_WARN("planner: %s", p.retime_note.c_str());
    }
    return true;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    bool have_joints = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      have_joints = static_cast<bool>(latest_);
    }
    // an infeasible plan is the target's (a grasp in the crate wall), not the planner's fault
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "%llu plans, %llu feasible, %llu requests refused",
                  static_cast<unsigned long long>(planned_.load()), static_cast<unsigned long long>(feasible_.load()),
                  static_cast<unsigned long long>(refused_.load()));
    stat.add("last solve ms", last_solve_ms_.load());
    stat.add("joint states", have_joints ? "received" : "none yet");
  }

  bool refuse(fruitpack_msgs::PlanTrajectory::Response& res, const std::string& why) {
    ++refused_;  // atomic: refuse is called with mutex_ held
    res.success = false;
    res.feasible = false;
    res.reason = why;
    ROS_WARN("planner: request refused: %s", why.c_str());
    return true;
  }

  std::unique_ptr<MotionPlanner> planner_;
  std::unique_ptr<dynamic_reconfigure::Server<fruitpack_motion::PlannerConfig>> reconfigure_;
  ros::Subscriber joints_, workcell_changed_;
  ros::ServiceServer service_;
  std::mutex mutex_, planning_;
  sensor_msgs::JointStateConstPtr latest_;
  diagnostic_updater::Updater diagnostics_;
  ros::WallTimer diagnostics_timer_;
  std::atomic<uint64_t> planned_{0}, feasible_{0}, refused_{0};
  std::atomic<double> last_solve_ms_{0.0};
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
