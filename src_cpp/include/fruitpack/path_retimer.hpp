#pragma once

#include <Eigen/Core>

#include <limits>
#include <string>
#include <vector>

#include "fruitpack/ilqr_planner.hpp"

namespace fruitpack {

// The limits a retimed trajectory keeps, already scaled (motion.limit_fraction of the
// description's). Joint velocity, acceleration and jerk per joint; along the path's Cartesian
// points (the TCP) a speed cap per waypoint and one acceleration bound (the held fruit's
// friction; infinity: none).
struct RetimeLimits {
  ArmVector velocity_max = ArmVector::Zero();
  ArmVector acceleration_max = ArmVector::Zero();
  ArmVector jerk_max = ArmVector::Zero();
  double tcp_acceleration_max = std::numeric_limits<double>::infinity();  // m/s^2
};

// One path to retime: joint waypoints (the planner's knots, N + 1 of them) and, optionally, the
// TCP's position at each with its speed cap (m/s; infinity: none).
struct RetimePath {
  std::vector<ArmVector> waypoints;
  std::vector<Eigen::Vector3d> tcp;   // empty, or one per waypoint
  std::vector<double> tcp_speed_max;  // empty, or one per waypoint
};

struct RetimedTrajectory {
  bool ok = false;
  std::string reason;               // why not, when not ok
  double dt = 0.0;                  // s between knots (the requested dt or a little less)
  std::vector<ArmVector> states;    // knots: the path's first waypoint to its last, at rest at both
  std::vector<ArmVector> controls;  // (states[k+1] - states[k]) / dt, one fewer
  std::vector<double> path_index;   // per control: where on the waypoints (fractional) it starts
  double duration = 0.0;            // s
  // Peaks over the knots as shares of the limits (1 = at the limit): velocity, acceleration
  // (finite differences of the controls), jerk, TCP acceleration.
  double peak_velocity = 0.0, peak_acceleration = 0.0, peak_jerk = 0.0, peak_tcp_acceleration = 0.0;
};

// Time-optimal retiming of a fixed path (TOPP-RA: Pham and Pham, "A new approach to time-optimal
// path parameterization based on reachability analysis", IEEE T-RO 2018): the waypoints joined by
// a natural cubic spline in joint space (the TCP's points by another), the squared path speed
// x = sdot^2 and the path acceleration u = sddot per waypoint under the joint velocity and
// acceleration limits, the TCP speed caps and acceleration bound; controllable sets backward from
// rest at the end, then the greatest admissible u forward from rest at the start. The result is
// sampled every dt (a little less, so that it ends on a knot). The knots' velocities, their
// differences (accelerations, piecewise constant between waypoints) and theirs (jerk) are
// checked against the limits, and where they exceed one the limits are scaled down by as much
// and the path retimed again (up to 8 times; then not ok, with the peaks).
RetimedTrajectory retimePath(const RetimePath& path, const RetimeLimits& limits, double dt);

// A natural cubic spline through equally spaced values (s = 0 .. n - 1), any dimension.
class NaturalSpline {
 public:
  explicit NaturalSpline(const Eigen::MatrixXd& values);  // rows: points, columns: dimensions
  Eigen::VectorXd value(double s) const;
  Eigen::VectorXd first(double s) const;   // d/ds
  Eigen::VectorXd second(double s) const;  // d2/ds2
  int points() const { return static_cast<int>(y_.rows()); }

 private:
  int segment(double s, double& t) const;
  Eigen::MatrixXd y_, m_;  // values and second derivatives at the points
};

}  // namespace fruitpack
