// GuardedVelocityController: ros_control's joint-velocity interface behind
// fruitpack::VelocityCommandGuard. Built only where ros_control is installed (see CMakeLists).
#include <controller_interface/controller.h>
#include <hardware_interface/joint_command_interface.h>
#include <pluginlib/class_list_macros.h>
#include <realtime_tools/realtime_buffer.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>

#include <memory>
#include <string>
#include <vector>

#include "fruitpack/robot_kinematics.hpp"
#include "fruitpack/velocity_command_guard.hpp"

namespace fruitpack_control {

class GuardedVelocityController : public controller_interface::Controller<hardware_interface::VelocityJointInterface> {
 public:
  bool init(hardware_interface::VelocityJointInterface* hw, ros::NodeHandle& nh) override {
    std::vector<std::string> names;
    if (!nh.getParam("joints", names) || names.size() != static_cast<std::size_t>(fruitpack::kArmDof)) {
      ROS_ERROR("GuardedVelocityController: ~joints must name the arm's %d joints", fruitpack::kArmDof);
      return false;
    }
    for (const auto& name : names) {
      try {
        joints_.push_back(hw->getHandle(name));
      } catch (const hardware_interface::HardwareInterfaceException& e) {
        ROS_ERROR("GuardedVelocityController: %s", e.what());
        return false;
      }
    }
    fruitpack::ControllerLimits limits;
    std::string urdf;
    std::vector<double> acc, jerk;
    if (!ros::param::get("robot_description", urdf) || !ros::param::get("fruitpack/robot/acceleration_max", acc) ||
        !ros::param::get("fruitpack/robot/jerk_max", jerk) || acc.size() != names.size() ||
        jerk.size() != names.size()) {
      ROS_ERROR(
          "GuardedVelocityController: needs /robot_description and 7 values in "
          "fruitpack/robot/acceleration_max and jerk_max (fruitpack_description)");
      return false;
    }
    try {
      const fruitpack::RobotKinematics kin(urdf, "panda_link0", "panda_link8");
      limits.position_min = kin.lowerLimits();
      limits.position_max = kin.upperLimits();
      limits.velocity_max = kin.velocityLimits();
    } catch (const std::exception& e) {
      ROS_ERROR("GuardedVelocityController: robot_description: %s", e.what());
      return false;
    }
    limits.acceleration_max = Eigen::Map<const fruitpack::ArmVector>(acc.data());
    limits.jerk_max = Eigen::Map<const fruitpack::ArmVector>(jerk.data());
    limits.position_margin = nh.param("position_margin", 0.02);
    try {
      guard_ = std::make_unique<fruitpack::VelocityCommandGuard>(limits, nh.param("command_timeout", 0.02));
    } catch (const std::invalid_argument& e) {
      ROS_ERROR("GuardedVelocityController: %s", e.what());
      return false;
    }
    // The callback runs outside the real-time loop: it only stamps and hands over the command.
    sub_ =
        nh.subscribe<std_msgs::Float64MultiArray>("command", 1, [this](const std_msgs::Float64MultiArrayConstPtr& msg) {
          buffer_.writeFromNonRT(Command{msg->data, ros::Time::now().toSec(), ++sent_});
        });
    return true;
  }

  void starting(const ros::Time&) override {
    guard_->stop("started: waiting for a command");
    used_ = sent_;
  }

  void update(const ros::Time& time, const ros::Duration& period) override {
    const Command* c = buffer_.readFromRT();
    if (c && c->seq != used_) {
      used_ = c->seq;
      const std::string why = guard_->setCommand(c->velocities, c->time);
      if (!why.empty()) ROS_WARN_THROTTLE(1.0, "GuardedVelocityController: %s: braking", why.c_str());
    }
    fruitpack::ArmVector q;
    for (int j = 0; j < fruitpack::kArmDof; ++j) q[j] = joints_[static_cast<std::size_t>(j)].getPosition();
    const fruitpack::ArmVector v = guard_->update(time.toSec(), q, period.toSec());
    for (int j = 0; j < fruitpack::kArmDof; ++j) joints_[static_cast<std::size_t>(j)].setCommand(v[j]);
  }

  void stopping(const ros::Time&) override {
    // Another controller takes over (or the controller manager stops): libfranka's own
    // stop behaviour applies from here; the guard only asks for zero.
    for (auto& joint : joints_) joint.setCommand(0.0);
  }

 private:
  struct Command {
    std::vector<double> velocities;
    double time = 0.0;
    unsigned long seq = 0;
  };
  std::vector<hardware_interface::JointHandle> joints_;
  std::unique_ptr<fruitpack::VelocityCommandGuard> guard_;
  realtime_tools::RealtimeBuffer<Command> buffer_;
  ros::Subscriber sub_;
  unsigned long sent_ = 0, used_ = 0;
};

}  // namespace fruitpack_control

PLUGINLIB_EXPORT_CLASS(fruitpack_control::GuardedVelocityController, controller_interface::ControllerBase)
