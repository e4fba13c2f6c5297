#pragma once

#include <vector>

#include "fruitpack/robot_kinematics.hpp"

namespace fruitpack {

struct IkOptions {
  int max_iterations = 200;
  double damping = 1e-2;
  double position_tolerance = 1e-5;     // m
  double orientation_tolerance = 1e-4;  // rad
  double joint_margin = 0.05;           // rad inside the limits
  double max_step = 0.3;                // rad per iteration
  int restarts = 16;                    // extra seeds tried when the given one fails
};

struct IkResult {
  JointVector q;
  bool converged = false;
  double position_error = 0.0;
  double orientation_error = 0.0;
};

// Damped least-squares inverse kinematics inside the joint limits (less a margin). Tries the
// given seed first, then a fixed, deterministic set of seeds spread over the joint space;
// returns the converged solution nearest to the first seed, or the best failure.
IkResult solveIk(const RobotKinematics& kinematics, const Eigen::Isometry3d& target, const JointVector& seed,
                 const IkOptions& options = {});

// Pose error (target - current) as a 6-vector: position, then rotation vector, base frame.
Eigen::Matrix<double, 6, 1> poseErrorVector(const Eigen::Isometry3d& current, const Eigen::Isometry3d& target);

}  // namespace fruitpack
