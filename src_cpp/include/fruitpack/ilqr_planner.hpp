#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

#include "fruitpack/inverse_kinematics.hpp"
#include "fruitpack/robot_kinematics.hpp"

namespace fruitpack {

constexpr int kArmDof = 7;
using ArmVector = Eigen::Matrix<double, kArmDof, 1>;
using ArmMatrix = Eigen::Matrix<double, kArmDof, kArmDof>;

// A pose the end effector must reach at a knot of the plan, with separate precisions.
struct PoseKeypoint {
  int step = 0;  // knot index in [1, horizon]
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  double position_weight = 1.0e3;     // residual scale per metre
  double orientation_weight = 3.0e2;  // residual scale per radian
  // The frame that must reach the target: the planner's end effector times this (identity:
  // the end effector itself; e.g. TCP -> camera optical frame for a viewpoint).
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
};

struct IlqrOptions {
  double dt = 0.05;  // s between knots
  int max_iterations = 100;
  double tolerance = 1e-7;       // stop when the relative cost decrease falls below this
  double control_weight = 1e-2;  // effort, per (rad/s)^2 and knot
  // Change of the joint velocities from knot to knot, per (rad/s)^2, counting a start and an
  // end at rest: keeps the plan's accelerations ones the controller can follow (0: off).
  double smoothness_weight = 0.0;
  double limit_weight = 1e4;             // joint-position and joint-velocity limit penalties
  double joint_margin = 0.05;            // rad inside each position limit
  double velocity_fraction = 0.8;        // fraction of Franka's velocity limit the plan may use
  double regularization = 1e-6;          // initial Levenberg-Marquardt term on Q_uu
  double stop_position_error = 1e-4;     // m: with every keypoint this close ...
  double stop_orientation_error = 1e-3;  // rad: ... and this, a small decrease ...
  double stop_tolerance = 1e-3;          // ... (relative) ends the optimisation early
  bool warm_start = true;                // start from joint-space lines through IK solutions of the keypoints
};

enum class StopReason { Converged, MaxIterations, LineSearchFailed, InvalidInput };
std::string toString(StopReason reason);

struct IlqrResult {
  std::vector<ArmVector> states;    // horizon + 1 knots, states[0] = q0
  std::vector<ArmVector> controls;  // horizon knots (joint velocities)
  std::vector<ArmMatrix> gains;     // feedback K_t: u = u_t + K_t (x - x_t)
  double cost = 0.0;
  double position_error = 0.0;     // m, at the last keypoint
  double orientation_error = 0.0;  // rad, at the last keypoint
  int iterations = 0;
  StopReason reason = StopReason::InvalidInput;
  std::string message;
  double solve_time_ms = 0.0;
};

// iLQR on the arm's kinematics in the recursive (Riccati) form: state = joint angles,
// control = joint velocities, x[t+1] = x[t] + u[t] dt. The cost sums SE(3) pose errors (log
// map) at the keypoints, control effort, and quadratic penalties that keep joints inside
// their limits (with a margin) and velocities inside Franka's. Gauss-Newton approximation of
// the cost Hessians, backtracking line search, adaptive regularisation. Deterministic.
class IlqrPlanner {
 public:
  IlqrPlanner(const RobotKinematics& kinematics, const JointVector& velocity_limits, IlqrOptions options = {});

  const IlqrOptions& options() const { return options_; }
  void setOptions(const IlqrOptions& options) { options_ = options; }

  // Plans `horizon` knots from q0 through the keypoints. Invalid input (wrong sizes,
  // non-finite values, keypoints outside [1, horizon]) gives reason InvalidInput and a
  // message, never an exception.
  IlqrResult plan(const JointVector& q0, int horizon, const std::vector<PoseKeypoint>& keypoints) const;

  // Pose error (position m, orientation rad) of the end effector at q against a target.
  std::pair<double, double> poseError(const ArmVector& q, const Eigen::Isometry3d& target,
                                      const Eigen::Isometry3d& tool = Eigen::Isometry3d::Identity()) const;

 private:
  struct Derivatives;
  double totalCost(const std::vector<ArmVector>& x, const std::vector<ArmVector>& u,
                   const std::vector<PoseKeypoint>& keypoints) const;
  double keypointCost(const ArmVector& q, const PoseKeypoint& kp) const;
  bool keypointsReached(const std::vector<ArmVector>& x, const std::vector<PoseKeypoint>& keypoints) const;
  double limitCost(const ArmVector& q) const;
  double velocityCost(const ArmVector& u) const;
  double smoothnessCost(const std::vector<ArmVector>& u) const;
  std::vector<ArmVector> warmStart(const ArmVector& q0, int horizon, const std::vector<PoseKeypoint>& keypoints) const;

  const RobotKinematics& kinematics_;
  IlqrOptions options_;
  ArmVector lower_, upper_, velocity_limit_;
};

}  // namespace fruitpack
