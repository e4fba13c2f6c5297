#include "fruitpack/ilqr_planner.hpp"

#include "kdl_eigen.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

namespace fruitpack {

std::string toString(StopReason reason) {
  switch (reason) {
    case StopReason::Converged:
      return "converged";
    case StopReason::MaxIterations:
      return "iteration cap";
    case StopReason::LineSearchFailed:
      return "line search found no decrease";
    case StopReason::InvalidInput:
      return "invalid input";
  }
  return "unknown";
}

namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Jacobian6 = Eigen::Matrix<double, 6, kArmDof>;

// Rotation error as a rotation vector: log(R_target^T R) expressed in the base frame.
Eigen::Vector3d rotationError(const Eigen::Matrix3d& R, const Eigen::Matrix3d& R_target) {
  const Eigen::AngleAxisd aa(R * R_target.transpose());
  return aa.axis() * aa.angle();
}

bool finite(const JointVector& v) { return v.allFinite(); }

}  // namespace

IlqrPlanner::IlqrPlanner(const RobotKinematics& kinematics, const JointVector& velocity_limits, IlqrOptions options)
    : kinematics_(kinematics), options_(options) {
  if (kinematics.numJoints() != kArmDof) throw std::invalid_argument("IlqrPlanner expects a 7-joint arm");
  if (velocity_limits.size() != kArmDof) throw std::invalid_argument("IlqrPlanner needs 7 velocity limits");
  lower_ = kinematics.lowerLimits();
  upper_ = kinematics.upperLimits();
  velocity_limit_ = velocity_limits;
}

std::pair<double, double> IlqrPlanner::poseError(const ArmVector& q, const Eigen::Isometry3d& target,
                                                 const Eigen::Isometry3d& tool) const {
  const Eigen::Isometry3d pose = kinematics_.forward(q) * tool;
  return {(pose.translation() - target.translation()).norm(), rotationError(pose.linear(), target.linear()).norm()};
}

double IlqrPlanner::keypointCost(const ArmVector& q, const PoseKeypoint& kp) const {
  const Eigen::Isometry3d pose = kinematics_.forward(q) * kp.tool;
  const double ep = kp.position_weight * (pose.translation() - kp.target.translation()).norm();
  const double er = kp.orientation_weight * rotationError(pose.linear(), kp.target.linear()).norm();
  return 0.5 * (ep * ep + er * er);
}

bool IlqrPlanner::keypointsReached(const std::vector<ArmVector>& x, const std::vector<PoseKeypoint>& keypoints) const {
  // The last keypoint (the goal) to the stop tolerances; via points to ten times them.
  int last = 0;
  for (const auto& kp : keypoints) last = std::max(last, kp.step);
  for (const auto& kp : keypoints) {
    const double scale = kp.step == last ? 1.0 : 10.0;
    const auto err = poseError(x[static_cast<std::size_t>(kp.step)], kp.target, kp.tool);
    if (err.first > scale * options_.stop_position_error || err.second > scale * options_.stop_orientation_error) {
      return false;
    }
  }
  return true;
}

double IlqrPlanner::limitCost(const ArmVector& q) const {
  const ArmVector lo = lower_.array() + options_.joint_margin;
  const ArmVector hi = upper_.array() - options_.joint_margin;
  const ArmVector over = (q - hi).cwiseMax(0.0) + (lo - q).cwiseMax(0.0);
  return 0.5 * options_.limit_weight * over.squaredNorm();
}

double IlqrPlanner::velocityCost(const ArmVector& u) const {
  const ArmVector vmax = velocity_limit_ * options_.velocity_fraction;
  const ArmVector over = (u.cwiseAbs() - vmax).cwiseMax(0.0);
  return 0.5 * options_.control_weight * u.squaredNorm() + 0.5 * options_.limit_weight * over.squaredNorm();
}

double IlqrPlanner::smoothnessCost(const std::vector<ArmVector>& u) const {
  if (options_.smoothness_weight <= 0.0 || u.empty()) return 0.0;
  double sum = u.front().squaredNorm() + u.back().squaredNorm();
  for (std::size_t t = 1; t < u.size(); ++t) sum += (u[t] - u[t - 1]).squaredNorm();
  return 0.5 * options_.smoothness_weight * sum;
}

double IlqrPlanner::totalCost(const std::vector<ArmVector>& x, const std::vector<ArmVector>& u,
                              const std::vector<PoseKeypoint>& keypoints) const {
  double cost = 0.0;
  for (std::size_t t = 0; t < u.size(); ++t) cost += velocityCost(u[t]) + limitCost(x[t + 1]);
  cost += smoothnessCost(u);
  for (const auto& kp : keypoints) cost += keypointCost(x[static_cast<std::size_t>(kp.step)], kp);
  return cost;
}

std::vector<ArmVector> IlqrPlanner::warmStart(const ArmVector& q0, int horizon,
                                              const std::vector<PoseKeypoint>& keypoints) const {
  std::vector<ArmVector> u(static_cast<std::size_t>(horizon), ArmVector::Zero());
  std::vector<const PoseKeypoint*> order;
  for (const auto& kp : keypoints) order.push_back(&kp);
  std::sort(order.begin(), order.end(), [](const PoseKeypoint* a, const PoseKeypoint* b) { return a->step < b->step; });
  IkOptions ik;
  ik.joint_margin = options_.joint_margin;
  // A warm start needs to be close, not exact: the optimisation does the rest.
  ik.position_tolerance = 1e-3;
  ik.orientation_tolerance = 1e-2;
  ArmVector q_prev = q0;
  int step_prev = 0;
  for (const PoseKeypoint* kp : order) {
    if (kp->step <= step_prev) continue;
    // IK of the end effector for the target expressed back through the tool.
    const ArmVector q_kp = solveIk(kinematics_, kp->target * kp->tool.inverse(), q_prev, ik).q;
    const ArmVector v = (q_kp - q_prev) / ((kp->step - step_prev) * options_.dt);
    for (int t = step_prev; t < kp->step; ++t) u[static_cast<std::size_t>(t)] = v;
    q_prev = q_kp;
    step_prev = kp->step;
  }
  return u;
}

IlqrResult IlqrPlanner::plan(const JointVector& q0_in, int horizon, const std::vector<PoseKeypoint>& keypoints) const {
  const auto start = std::chrono::steady_clock::now();
  IlqrResult result;
  auto finish = [&](StopReason reason, std::string message) {
    result.reason = reason;
    result.message = std::move(message);
    result.solve_time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return result;
  };
  if (q0_in.size() != kArmDof || !finite(q0_in))
    return finish(StopReason::InvalidInput, "q0 must hold 7 finite values");
  for (int j = 0; j < kArmDof; ++j) {
    if (q0_in[j] < lower_[j] - kJointLimitTolerance || q0_in[j] > upper_[j] + kJointLimitTolerance) {
      return finish(StopReason::InvalidInput, "q0 is outside the limits of joint " + std::to_string(j + 1));
    }
  }
  if (horizon < 1) return finish(StopReason::InvalidInput, "horizon must be at least 1");
  if (keypoints.empty()) return finish(StopReason::InvalidInput, "no keypoints");
  for (const auto& kp : keypoints) {
    if (kp.step < 1 || kp.step > horizon) return finish(StopReason::InvalidInput, "keypoint step outside [1, horizon]");
    if (!kp.target.matrix().allFinite() || !std::isfinite(kp.position_weight) ||
        !std::isfinite(kp.orientation_weight)) {
      return finish(StopReason::InvalidInput, "keypoint target or weights not finite");
    }
    if (!kp.tool.matrix().allFinite()) {
      return finish(StopReason::InvalidInput, "keypoint tool transform not finite");
    }
  }
  const double dt = options_.dt;
  const auto T = static_cast<std::size_t>(horizon);
  const ArmVector q0 = q0_in;
  std::vector<ArmVector> x(T + 1, q0), u(T, ArmVector::Zero());
  if (options_.warm_start) {
    u = warmStart(q0, horizon, keypoints);
    for (std::size_t t = 0; t < T; ++t) x[t + 1] = x[t] + dt * u[t];
  }
  // The smoothness cost on the change of controls is a stage cost of the state augmented with
  // the previous control, p_t = u_{t-1} (p_0 = 0, at rest): z = (q, p), q' = q + dt u, p' = u.
  // The value function then carries the blocks Vq, Vp, Vqq, Vqp, Vpp. (Holding the neighbours
  // fixed instead, a diagonal approximation, took 32 to 45 iterations on a dispose; this converges
  // as the problem without the term does.) K_q feeds back the joints, K_p the previous control.
  const double w = std::max(options_.smoothness_weight, 0.0);
  std::vector<ArmVector> k_ff(T, ArmVector::Zero());
  std::vector<ArmMatrix> Kq(T, ArmMatrix::Zero()), Kp(T, ArmMatrix::Zero());
  // keypoints by knot
  std::vector<std::vector<const PoseKeypoint*>> at(T + 1);
  for (const auto& kp : keypoints) at[static_cast<std::size_t>(kp.step)].push_back(&kp);

  double cost = totalCost(x, u, keypoints);
  double reg = options_.regularization;
  const ArmVector lo = lower_.array() + options_.joint_margin;
  const ArmVector hi = upper_.array() - options_.joint_margin;
  const ArmVector vmax = velocity_limit_ * options_.velocity_fraction;
  const double alphas[] = {1.0, 0.5, 0.25, 0.1, 0.05, 0.01, 0.002};
  StopReason reason = StopReason::MaxIterations;
  const ArmMatrix I = ArmMatrix::Identity();

  Eigen::Isometry3d pose;
  Jacobian jac_dyn;
  auto addStateCost = [&](std::size_t t, ArmVector& lx, ArmMatrix& lxx) {
    const ArmVector& q = x[t];
    for (int j = 0; j < kArmDof; ++j) {
      if (q[j] > hi[j]) {
        lx[j] += options_.limit_weight * (q[j] - hi[j]);
        lxx(j, j) += options_.limit_weight;
      } else if (q[j] < lo[j]) {
        lx[j] += options_.limit_weight * (q[j] - lo[j]);
        lxx(j, j) += options_.limit_weight;
      }
    }
    for (const PoseKeypoint* kp : at[t]) {
      kinematics_.forwardWithJacobian(q, pose, jac_dyn);
      detail::applyTool(kp->tool, pose, jac_dyn);
      const Jacobian6 J = jac_dyn;
      Vector6 r;
      r.head<3>() = kp->position_weight * (pose.translation() - kp->target.translation());
      r.tail<3>() = kp->orientation_weight * rotationError(pose.linear(), kp->target.linear());
      Jacobian6 Jr;
      Jr.topRows<3>() = kp->position_weight * J.topRows<3>();
      Jr.bottomRows<3>() = kp->orientation_weight * J.bottomRows<3>();
      lx += Jr.transpose() * r;
      lxx += Jr.transpose() * Jr;
    }
  };
  for (int it = 0; it < options_.max_iterations; ++it) {
    result.iterations = it + 1;
    // ---- backward pass (Gauss-Newton cost derivatives along the current trajectory)
    bool backward_ok = false;
    while (!backward_ok) {
      // terminal: the goal's state cost and the end at rest, 1/2 w |p_T|^2 (p_T = u_{T-1})
      ArmVector Vq = ArmVector::Zero(), Vp = w * u[T - 1];
      ArmMatrix Vqq = ArmMatrix::Zero(), Vqp = ArmMatrix::Zero(), Vpp = w * I;
      addStateCost(T, Vq, Vqq);
      backward_ok = true;
      for (std::size_t tt = T; tt-- > 0;) {
        const ArmVector p = tt > 0 ? u[tt - 1] : ArmVector::Zero();
        // control cost at knot tt: effort, 1/2 w |u - p|^2, the velocity limit penalty
        ArmVector lu = options_.control_weight * u[tt] + w * (u[tt] - p);
        ArmMatrix luu = (options_.control_weight + w) * I;
        for (int j = 0; j < kArmDof; ++j) {
          const double over = std::abs(u[tt][j]) - vmax[j];
          if (over > 0) {
            lu[j] += options_.limit_weight * over * (u[tt][j] > 0 ? 1.0 : -1.0);
            luu(j, j) += options_.limit_weight;
          }
        }
        const ArmVector Qu = lu + dt * Vq + Vp;
        ArmMatrix Quu = luu + dt * dt * Vqq + dt * (Vqp + Vqp.transpose()) + Vpp;
        const ArmMatrix Quq = dt * Vqq + Vqp.transpose();  // d2Q / du dq
        // d2Q / du dp = -w I (the smoothness term alone)
        Quu.diagonal().array() += reg;
        const Eigen::LLT<ArmMatrix> llt(Quu);
        if (llt.info() != Eigen::Success) {
          reg = std::max(reg * 10.0, 1e-6);
          backward_ok = false;
          break;
        }
        k_ff[tt] = -llt.solve(Qu);
        Kq[tt] = -llt.solve(Quq);
        Kp[tt] = w * llt.solve(I);
        // With k = -Quu^-1 Qu and K = -Quu^-1 Qux the value update reduces to V = Q + Qux^T (k, K).
        ArmVector Vq_new = Vq + Quq.transpose() * k_ff[tt];
        ArmVector Vp_new = w * (p - u[tt]) - w * k_ff[tt];
        ArmMatrix Vqq_new = Vqq + Quq.transpose() * Kq[tt];
        const ArmMatrix Vqp_new = Quq.transpose() * Kp[tt];
        const ArmMatrix Vpp_new = w * I - w * Kp[tt];
        // state cost at knot tt (knot 0 is fixed: its cost does not matter)
        if (tt > 0) addStateCost(tt, Vq_new, Vqq_new);
        Vq = Vq_new;
        Vp = Vp_new;
        Vqq = 0.5 * (Vqq_new + Vqq_new.transpose());
        Vqp = Vqp_new;
        Vpp = 0.5 * (Vpp_new + Vpp_new.transpose());
      }
      if (reg > 1e10) {
        result.states = x;
        result.controls = u;
        result.position_error = std::numeric_limits<double>::infinity();
        result.orientation_error = std::numeric_limits<double>::infinity();
        return finish(StopReason::LineSearchFailed, "regularisation diverged");
      }
    }
    // ---- forward pass with backtracking line search
    bool accepted = false;
    double new_cost = cost;
    std::vector<ArmVector> xn(T + 1), un(T);
    for (double alpha : alphas) {
      xn[0] = q0;
      for (std::size_t t = 0; t < T; ++t) {
        const ArmVector dp = t > 0 ? ArmVector(un[t - 1] - u[t - 1]) : ArmVector::Zero();
        un[t] = u[t] + alpha * k_ff[t] + Kq[t] * (xn[t] - x[t]) + Kp[t] * dp;
        xn[t + 1] = xn[t] + dt * un[t];
      }
      new_cost = totalCost(xn, un, keypoints);
      if (std::isfinite(new_cost) && new_cost < cost) {
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      reg *= 10.0;
      if (reg > 1e8) {
        reason = StopReason::LineSearchFailed;
        break;
      }
      continue;
    }
    const double decrease = (cost - new_cost) / std::max(cost, 1e-12);
    x.swap(xn);
    u.swap(un);
    cost = new_cost;
    reg = std::max(reg / 10.0, 1e-9);
    if (decrease < options_.tolerance || (decrease < options_.stop_tolerance && keypointsReached(x, keypoints))) {
      reason = StopReason::Converged;
      break;
    }
  }
  result.states = std::move(x);
  result.controls = std::move(u);
  result.gains = std::move(Kq);
  result.cost = cost;
  const PoseKeypoint* last = &keypoints.front();
  for (const auto& kp : keypoints)
    if (kp.step >= last->step) last = &kp;
  const auto err = poseError(result.states[static_cast<std::size_t>(last->step)], last->target, last->tool);
  result.position_error = err.first;
  result.orientation_error = err.second;
  return finish(reason, toString(reason));
}

}  // namespace fruitpack
