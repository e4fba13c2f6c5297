#include "fruitpack/inverse_kinematics.hpp"

#include <Eigen/Cholesky>

#include <limits>
#include <random>

namespace fruitpack {

Eigen::Matrix<double, 6, 1> poseErrorVector(const Eigen::Isometry3d& current, const Eigen::Isometry3d& target) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = target.translation() - current.translation();
  const Eigen::AngleAxisd aa(target.linear() * current.linear().transpose());
  e.tail<3>() = aa.axis() * aa.angle();
  return e;
}

namespace {

IkResult solveFrom(const RobotKinematics& kin, const Eigen::Isometry3d& target, JointVector q, const IkOptions& o) {
  const JointVector lo = kin.lowerLimits().array() + o.joint_margin;
  const JointVector hi = kin.upperLimits().array() - o.joint_margin;
  q = q.cwiseMax(lo).cwiseMin(hi);
  IkResult r;
  Eigen::Isometry3d pose;
  Jacobian J;
  const Eigen::Matrix<double, 6, 6> damp = o.damping * o.damping * Eigen::Matrix<double, 6, 6>::Identity();
  for (int it = 0; it <= o.max_iterations; ++it) {
    kin.forwardWithJacobian(q, pose, J);
    const Eigen::Matrix<double, 6, 1> e = poseErrorVector(pose, target);
    r.position_error = e.head<3>().norm();
    r.orientation_error = e.tail<3>().norm();
    if (r.position_error < o.position_tolerance && r.orientation_error < o.orientation_tolerance) {
      r.converged = true;
      break;
    }
    if (it == o.max_iterations) break;
    JointVector dq = J.transpose() * (J * J.transpose() + damp).ldlt().solve(e);
    const double n = dq.norm();
    if (n > o.max_step) dq *= o.max_step / n;
    q = (q + dq).cwiseMax(lo).cwiseMin(hi);
  }
  r.q = q;
  return r;
}

}  // namespace

IkResult solveIk(const RobotKinematics& kinematics, const Eigen::Isometry3d& target, const JointVector& seed,
                 const IkOptions& options) {
  IkResult best = solveFrom(kinematics, target, seed, options);
  if (best.converged || options.restarts <= 0) return best;
  std::mt19937 rng(12345);  // fixed: the same target and seed always give the same answer
  double best_distance = std::numeric_limits<double>::infinity();
  IkResult best_failure = best;
  bool found = false;
  for (int k = 0; k < options.restarts; ++k) {
    JointVector s(kinematics.numJoints());
    for (int j = 0; j < s.size(); ++j) {
      std::uniform_real_distribution<double> u(kinematics.lowerLimits()[j], kinematics.upperLimits()[j]);
      s[j] = u(rng);
    }
    const IkResult r = solveFrom(kinematics, target, s, options);
    if (r.converged) {
      const double d = (r.q - seed).norm();
      if (d < best_distance) {
        best_distance = d;
        best = r;
        found = true;
      }
    } else if (r.position_error + 0.1 * r.orientation_error <
               best_failure.position_error + 0.1 * best_failure.orientation_error) {
      best_failure = r;
    }
  }
  return found ? best : best_failure;
}

}  // namespace fruitpack
