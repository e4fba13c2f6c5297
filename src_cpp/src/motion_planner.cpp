#include "fruitpack/motion_planner.hpp"

#include "fruitpack/path_retimer.hpp"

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
    case TrajectoryType::Push:
      return "push";
  }
  return "unknown";
}

namespace {
// The fingers closed (a push), for the collision check: run() reads an opening of 0 as fully open.
constexpr double kClosedOpening = 1e-4;

IlqrOptions withMotion(IlqrOptions o, const MotionOptions& motion) {
  o.dt = motion.dt;
  o.smoothness_weight = motion.smoothness_weight;
  return o;
}
}  // namespace

MotionPlanner::MotionPlanner(const std::string& urdf_xml, const Eigen::Isometry3d& tcp_to_camera,
                             std::vector<WorldBox> world, MotionOptions options, IlqrOptions ilqr,
                             JointDynamicsLimits limits)
    : kinematics_(urdf_xml, "panda_link0", "panda_hand_tcp"),
      tcp_to_camera_(tcp_to_camera),
      collision_(urdf_xml, std::move(world)),
      options_(std::move(options)),
      planner_(kinematics_, kinematics_.velocityLimits(), withMotion(ilqr, options_)),
      limits_(std::move(limits)) {
  const std::string why = checkOptions(options_);
  if (!why.empty()) throw std::invalid_argument(why);
}

std::string MotionPlanner::checkOptions(const MotionOptions& o) {
  if (o.grasp_horizon.size() != 2 || o.dispose_horizon.size() != 3 || o.return_horizon.size() != 2 ||
      o.push_horizon.size() != 3) {
    return "horizons: grasp needs 2 knots, dispose 3, return 2, push 3";
  }
  for (const auto* h : {&o.grasp_horizon, &o.dispose_horizon, &o.return_horizon, &o.push_horizon}) {
    for (std::size_t k = 0; k < h->size(); ++k) {
      if ((*h)[k] < 1 || (k > 0 && (*h)[k] <= (*h)[k - 1])) return "horizon knots must be positive and increasing";
    }
  }
  if (o.viewpoint_horizon < 1) return "the viewpoint horizon must be positive";
  if (!(o.feasibility_threshold > 0.0) || !std::isfinite(o.feasibility_threshold)) {
    return "the feasibility threshold must be positive";
  }
  if (o.escape_knots < 0) return "escape_knots must not be negative";
  if (!(o.carried_radius >= 0.0) || !std::isfinite(o.carried_radius)) return "the carried radius must not be negative";
  if (!(o.line_tolerance > 0.0) || !std::isfinite(o.line_tolerance)) return "the line tolerance must be positive";
  if (!(o.line_position_weight > 0.0) || !(o.line_orientation_weight > 0.0) || !std::isfinite(o.line_position_weight) ||
      !std::isfinite(o.line_orientation_weight)) {
    return "the line weights must be positive";
  }
  if (!(o.smoothness_weight >= 0.0) || !std::isfinite(o.smoothness_weight)) {
    return "the smoothness weight must not be negative";
  }
  if (!(o.limit_fraction > 0.0 && o.limit_fraction <= 1.0)) return "the limit fraction must be in (0, 1]";
  if (!(o.retime_dt > 0.0) || !std::isfinite(o.retime_dt)) return "the retime dt must be positive";
  if (!(o.retime_tcp_speed > 0.0) || !std::isfinite(o.retime_tcp_speed)) return "the retime TCP speed must be positive";
  if (!(o.approach_speed > 0.0) || !std::isfinite(o.approach_speed)) return "the approach speed must be positive";
  return "";
}

std::string MotionPlanner::setOptions(const MotionOptions& options) {
  std::string why = checkOptions(options);
  if (!why.empty()) return why;
  if (options.dt != options_.dt) return "dt is fixed when the planner is built";
  options_ = options;
  planner_.setOptions(withMotion(planner_.options(), options_));
  return "";
}

Eigen::Isometry3d MotionPlanner::backOff(const Eigen::Isometry3d& pose, double extra_height) const {
  const Eigen::Vector3d approach = pose.linear().col(2);
  double distance = options_.z_offset;
  const double rise = -approach.z();  // height gained per metre backed off
  if (rise > 0.1)
    distance = std::max(distance, (options_.clearance_height + extra_height - pose.translation().z()) / rise);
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

std::optional<Eigen::Isometry3d> MotionPlanner::tcpAt(const JointVector& q0) const {
  if (q0.size() != kArmDof || !q0.allFinite()) return std::nullopt;  // the iLQR refuses it with a reason
  return kinematics_.forward(q0);
}

Eigen::Isometry3d MotionPlanner::liftFrom(const Eigen::Isometry3d& tcp, const Eigen::Isometry3d& reference,
                                          double extra_height) const {
  Eigen::Isometry3d out = tcp;
  out.translation() += backOff(reference, extra_height).translation() - reference.translation();
  return out;
}

bool MotionPlanner::startsAt(const Eigen::Isometry3d& tcp, const Eigen::Isometry3d& pose) const {
  return (tcp.translation() - pose.translation()).norm() < options_.start_tolerance;
}

bool MotionPlanner::startsLow(const Eigen::Isometry3d& tcp) const {
  return tcp.translation().z() < options_.clearance_height && -tcp.linear()(2, 2) > 0.1;
}

void MotionPlanner::addLineKeypoints(const LineSegment& line, std::vector<PoseKeypoint>& keypoints) const {
  const Eigen::Quaterniond q_from(line.from.linear()), q_to(line.to.linear());
  const int n = line.last - line.first;
  for (int k = 1; k < n; ++k) {
    const double tau = static_cast<double>(k) / n;
    const double s = tau * tau * (3.0 - 2.0 * tau);  // zero speed at both ends
    PoseKeypoint kp;
    kp.step = line.first + k;
    kp.target = Eigen::Isometry3d::Identity();
    kp.target.translation() = (1.0 - s) * line.from.translation() + s * line.to.translation();
    kp.target.linear() = q_from.slerp(s, q_to).toRotationMatrix();
    kp.position_weight = options_.line_position_weight;
    kp.orientation_weight = options_.line_orientation_weight;
    keypoints.push_back(kp);
  }
}

double MotionPlanner::lineDeviation(const std::vector<ArmVector>& states, const std::vector<LineSegment>& lines) const {
  double worst = 0.0;
  for (const auto& line : lines) {
    const Eigen::Vector3d a = line.from.translation(), ab = line.to.translation() - a;
    const double len2 = std::max(ab.squaredNorm(), 1e-12);
    for (int t = line.first; t <= line.last && t < static_cast<int>(states.size()); ++t) {
      const Eigen::Vector3d p = kinematics_.forward(states[static_cast<std::size_t>(t)]).translation();
      const double s = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
      worst = std::max(worst, (p - (a + s * ab)).norm());
    }
  }
  return worst;
}

MotionPlan MotionPlanner::run(TrajectoryType type, const JointVector& q0, int horizon,
                              std::vector<PoseKeypoint> keypoints, std::vector<LineSegment> lines,
                              CarriedObject carried, double opening, double carried_acceleration) const {
  MotionPlan plan;
  plan.type = type;
  for (const auto& kp : keypoints) plan.keypoint_steps.push_back(kp.step);
  if (!options_.straight_segments) lines.clear();
  for (const auto& line : lines) addLineKeypoints(line, keypoints);
  plan.lines = lines;
  plan.ilqr = planner_.plan(q0, horizon, keypoints);
  plan.dt = options_.dt;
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
  plan.reached = true;
  plan.line_deviation = lineDeviation(plan.ilqr.states, plan.lines);
  if (plan.line_deviation > options_.line_tolerance) {
    std::ostringstream s;
    s << "leaves its straight segment by " << plan.line_deviation * 1000.0 << " mm (tolerance "
      << options_.line_tolerance * 1000.0 << " mm)";
    plan.reason = s.str();
    return plan;
  }
  std::vector<JointVector> knots(plan.ilqr.states.begin(), plan.ilqr.states.end());
  plan.collision =
      collision_.checkPath(knots, options_.collision_substeps, opening > 0.0 ? opening : options_.gripper_opening,
                           options_.escape_knots, carried.radius, carried.from_knot, carried.until_knot);
  if (plan.collision) {
    std::ostringstream s;
    s << plan.collision->link << " hits " << plan.collision->obstacle << " at knot " << plan.collision->knot;
    plan.reason = s.str();
    return plan;
  }
  plan.feasible = true;
  plan.planned_duration = plan.dt * static_cast<double>(plan.ilqr.controls.size());
  if (options_.retime) retime(plan, carried_acceleration);
  return plan;
}

void MotionPlanner::retime(MotionPlan& plan, double carried_acceleration) const {
  if (!(limits_.acceleration_max.array() > 0.0).all() || !(limits_.jerk_max.array() > 0.0).all()) {
    plan.retime_note = "not retimed: the planner was given no joint acceleration and jerk limits";
    return;
  }
  const auto& states = plan.ilqr.states;
  const std::size_t n = states.size();
  RetimePath path;
  path.waypoints = states;
  for (const auto& q : states) path.tcp.push_back(kinematics_.forward(q).translation());
  path.tcp_speed_max.assign(n, options_.retime_tcp_speed);
  // A grasp's approach and a push's lines meet fruit: slow there, as the guarded approach needs.
  if (plan.type == TrajectoryType::Grasp || plan.type == TrajectoryType::Push)
    for (const auto& line : plan.lines)
      for (int k = std::max(line.first, 0); k <= line.last && k < static_cast<int>(n); ++k)
        path.tcp_speed_max[static_cast<std::size_t>(k)] = options_.approach_speed;
  const double f = options_.limit_fraction;
  RetimeLimits l;
  l.velocity_max = f * ArmVector(kinematics_.velocityLimits());
  l.acceleration_max = f * limits_.acceleration_max;
  l.jerk_max = f * limits_.jerk_max;
  l.tcp_acceleration_max = carried_acceleration;
  const RetimedTrajectory r = retimePath(path, l, options_.retime_dt);
  if (!r.ok) {
    plan.retime_note = "not retimed: " + r.reason;
    return;
  }
  // Knot indices of the plan (keypoints, lines) move to the retimed knot that reaches them.
  const auto knotOf = [&r](int original) {
    const auto it = std::lower_bound(r.path_index.begin(), r.path_index.end(), static_cast<double>(original) - 1e-9);
    return static_cast<int>(it - r.path_index.begin());
  };
  for (auto& step : plan.keypoint_steps) step = knotOf(step);
  for (auto& line : plan.lines) {
    line.first = knotOf(line.first);
    line.last = knotOf(line.last);
  }
  // The iLQR's feedback gains follow their place on the path.
  std::vector<ArmMatrix> gains;
  if (!plan.ilqr.gains.empty())
    for (const double s : r.path_index)
      gains.push_back(plan.ilqr.gains[std::min(static_cast<std::size_t>(s), plan.ilqr.gains.size() - 1)]);
  plan.ilqr.states = r.states;
  plan.ilqr.controls = r.controls;
  plan.ilqr.gains = std::move(gains);
  plan.dt = r.dt;
  plan.retimed = true;
  plan.peak_velocity = f * r.peak_velocity;
  plan.peak_acceleration = f * r.peak_acceleration;
  plan.peak_jerk = f * r.peak_jerk;
  plan.peak_tcp_acceleration = r.peak_tcp_acceleration;
}

MotionPlan MotionPlanner::viewpoint(const JointVector& q0, const Eigen::Isometry3d& camera_pose) const {
  PoseKeypoint kp = goal(options_.viewpoint_horizon, camera_pose);
  kp.orientation_weight = options_.viewpoint_orientation_weight;
  kp.tool = tcp_to_camera_;
  const auto tcp = tcpAt(q0);
  if (!tcp || !startsLow(*tcp)) return run(TrajectoryType::Viewpoint, q0, options_.viewpoint_horizon, {kp});
  const int out = std::max(1, options_.viewpoint_horizon / 3);
  const Eigen::Isometry3d clear = liftFrom(*tcp, *tcp);
  return run(TrajectoryType::Viewpoint, q0, options_.viewpoint_horizon, {via(out, clear), kp}, {{0, out, *tcp, clear}});
}

std::optional<MotionPlan> MotionPlanner::refuseOpening(TrajectoryType type, double opening) const {
  if (opening >= 0.0 && opening <= options_.gripper_opening) return std::nullopt;
  MotionPlan refused;
  refused.type = type;
  refused.ilqr.reason = StopReason::InvalidInput;
  std::ostringstream s;
  s << "gripper opening " << opening << " m outside [0, " << options_.gripper_opening << "]";
  refused.reason = refused.ilqr.message = s.str();
  return refused;
}

MotionPlan MotionPlanner::grasp(const JointVector& q0, const Eigen::Isometry3d& grasp_pose, double opening) const {
  if (auto refused = refuseOpening(TrajectoryType::Grasp, opening)) return *refused;
  const auto& h = options_.grasp_horizon;
  const Eigen::Isometry3d above = backOff(grasp_pose);
  return run(TrajectoryType::Grasp, q0, h[1], {via(h[0], above), goal(h[1], grasp_pose)},
             {{h[0], h[1], above, grasp_pose}}, {}, opening);
}

MotionPlan MotionPlanner::dispose(const JointVector& q0, const Eigen::Isometry3d& grasp_pose,
                                  const Eigen::Isometry3d& cell_pose, double opening,
                                  double carried_acceleration) const {
  if (auto refused = refuseOpening(TrajectoryType::Dispose, opening)) return *refused;
  const auto& h = options_.dispose_horizon;
  const double r = options_.carried_radius;
  const Eigen::Isometry3d above = backOff(cell_pose, r);
  // The carried sphere (a bound on any fruit) is checked from the lift until above the cell: the
  // straight descent into the cell places the fruit between that cell's rims, lower than the
  // bound would allow; the hand and fingers are checked all the way down.
  const auto through = [&](const Eigen::Isometry3d& lifted, const std::optional<Eigen::Isometry3d>& lift_from) {
    std::vector<LineSegment> lines{{h[1], h[2], above, cell_pose}};
    if (lift_from) lines.push_back({0, h[0], *lift_from, lifted});
    return run(TrajectoryType::Dispose, q0, h[2], {via(h[0], lifted), via(h[1], above), goal(h[2], cell_pose)}, lines,
               {r, h[0], h[1] + 1}, opening, carried_acceleration);
  };
  const auto tcp = tcpAt(q0);
  if (!tcp || !startsAt(*tcp, grasp_pose)) return through(backOff(grasp_pose, r), std::nullopt);
  // The usual case: straight out of the pile from where the hand is, back along the approach.
  MotionPlan along = through(liftFrom(*tcp, grasp_pose, r), tcp);
  if (along.feasible || along.ilqr.reason == StopReason::InvalidInput) return along;
  // A tilted approach near the crate wall may have no straight way back along it within the
  // joint limits, or carry the fruit into the wall on the way over: then straight up, and
  // higher still (the iLQR's path from the lift to the cell sags below its ends).
  for (const double extra : {r, r + options_.z_offset}) {
    MotionPlan up = through(liftUp(*tcp, extra), tcp);
    if (up.feasible) return up;
    along.reason += "; lifted " + std::to_string(static_cast<int>(std::lround(extra * 1000.0))) +
                    " mm above the clearance height instead: " + up.reason;
  }
  return along;
}

Eigen::Isometry3d MotionPlanner::liftUp(const Eigen::Isometry3d& tcp, double extra_height) const {
  Eigen::Isometry3d out = tcp;
  out.translation().z() = std::max(tcp.translation().z() + options_.z_offset, options_.clearance_height + extra_height);
  return out;
}

MotionPlan MotionPlanner::returnToView(const JointVector& q0, const Eigen::Isometry3d& cell_pose,
                                       const Eigen::Isometry3d& camera_pose) const {
  const auto& h = options_.return_horizon;
  PoseKeypoint view = goal(h[1], camera_pose);
  view.orientation_weight = options_.viewpoint_orientation_weight;
  view.tool = tcp_to_camera_;
  const auto tcp = tcpAt(q0);
  if (!tcp || !startsAt(*tcp, cell_pose)) {
    return run(TrajectoryType::Return, q0, h[1], {via(h[0], backOff(cell_pose)), view});
  }
  const Eigen::Isometry3d retreat = liftFrom(*tcp, cell_pose);
  return run(TrajectoryType::Return, q0, h[1], {via(h[0], retreat), view}, {{0, h[0], *tcp, retreat}});
}

MotionPlan MotionPlanner::push(const JointVector& q0, const Eigen::Isometry3d& start,
                               const Eigen::Isometry3d& end) const {
  const auto& h = options_.push_horizon;
  const Eigen::Isometry3d above = backOff(start);
  return run(TrajectoryType::Push, q0, h[2], {via(h[0], above), goal(h[1], start), goal(h[2], end)},
             {{h[0], h[1], above, start}, {h[1], h[2], start, end}}, {}, kClosedOpening);
}

}  // namespace fruitpack
