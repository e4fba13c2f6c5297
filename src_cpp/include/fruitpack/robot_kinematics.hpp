#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

namespace fruitpack {

using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1>;
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// How far past a joint limit a measured state may sit and still be planned and tracked from:
// in simulation the joint ranges are soft constraints, and a contact can push a joint a few
// mrad beyond one. The planner starts from such a state, and the controller runs such a plan
// (its commands only move a joint past its limit back inside).
constexpr double kJointLimitTolerance = 0.01;  // rad

// Forward kinematics and the geometric Jacobian of one frame of the robot, built with KDL
// from the URDF (the robot's single description). ROS-free: it parses the URDF text itself.
class RobotKinematics {
 public:
  // Loads the chain base_link -> tip_link from URDF text. Throws std::invalid_argument if the
  // URDF does not parse or the chain does not exist.
  RobotKinematics(const std::string& urdf_xml, const std::string& base_link = "panda_link0",
                  const std::string& tip_link = "panda_hand_tcp");
  static RobotKinematics fromFile(const std::string& urdf_path, const std::string& base_link = "panda_link0",
                                  const std::string& tip_link = "panda_hand_tcp");
  ~RobotKinematics();
  RobotKinematics(RobotKinematics&&) noexcept;
  RobotKinematics& operator=(RobotKinematics&&) noexcept;

  int numJoints() const;
  const std::vector<std::string>& jointNames() const;
  const JointVector& lowerLimits() const;
  const JointVector& upperLimits() const;
  const JointVector& velocityLimits() const;
  const std::string& baseLink() const;
  const std::string& tipLink() const;

  // A fixed transform after the chain's tip: the frame whose kinematics are computed becomes
  // tip * tool (e.g. panda_link8 * hand-eye mount * optical frame for the camera).
  void setTool(const Eigen::Isometry3d& tool);
  const Eigen::Isometry3d& tool() const;

  // Pose of the tip (times the tool) in the base frame. Throws std::invalid_argument on a
  // wrong-size q.
  Eigen::Isometry3d forward(const JointVector& q) const;
  // Geometric Jacobian of that frame, expressed in the base frame, reference point at its
  // origin: rows 0-2 linear velocity, rows 3-5 angular velocity.
  Jacobian jacobian(const JointVector& q) const;
  // Both at once (one pass of forward kinematics).
  void forwardWithJacobian(const JointVector& q, Eigen::Isometry3d& pose, Jacobian& jac) const;
  bool withinLimits(const JointVector& q, double margin = 0.0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fruitpack
