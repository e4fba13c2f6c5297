#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "fruitpack/arm_collision.hpp"
#include "fruitpack/ilqr_planner.hpp"

namespace fruitpack {

enum class TrajectoryType { Viewpoint, Grasp, Dispose, Return, Push };
std::string toString(TrajectoryType type);

struct MotionOptions {
  double dt = 0.05;                                // s between knots
  double z_offset = 0.10;                          // m: pre-grasp / pre-dispose back along the gripper z
  double clearance_height = 0.20;                  // m: via points back off further along the approach until
                                                   // the TCP is this high (clear of the crate walls and tray)
  std::vector<int> grasp_horizon{40, 100};         // knots: pre-grasp, grasp (fruitpack.yaml says why)
  std::vector<int> dispose_horizon{45, 100, 200};  // knots: pre-grasp (lift), pre-dispose, cell
  int viewpoint_horizon = 60;
  std::vector<int> return_horizon{30, 70};     // knots: pre-dispose (the retreat), the first viewpoint
  std::vector<int> push_horizon{40, 60, 100};  // knots: above the push's start, its start, its end
  double feasibility_threshold = 0.001;        // m, final end-effector position error (thesis section 5)
  int collision_substeps = 4;                  // checks between knots
  int escape_knots = 10;                       // a plan starting in collision must be free within these
  double gripper_opening = 0.08;               // m, fingers' opening assumed for collision checks
  double via_position_weight = 3.0e2;          // via points need not be as precise as the goal
  double via_orientation_weight = 1.0e2;
  double goal_position_weight = 1.0e3;
  double goal_orientation_weight = 3.0e2;
  double viewpoint_orientation_weight = 1.0e3;  // a view needs a precise orientation
  // The approach to a grasp, the lift out of the crate, the descent into a cell and the retreat
  // from it follow straight lines along the gripper's z axis: a keypoint at every knot of the
  // segment, on the line with a smooth time scaling (the iLQR alone curves them by 8-18 mm).
  bool straight_segments = true;
  double line_position_weight = 1.0e3;
  double line_orientation_weight = 3.0e2;
  double line_tolerance = 0.003;  // m: a plan leaving a straight segment by more is infeasible
  double start_tolerance = 0.02;  // m: a dispose (return) this close to its grasp (cell) lifts straight
  // The fruit held during a dispose, a sphere about the TCP: the lift rises this much higher
  // and the plan is checked with it from the end of the lift on (0: not modelled).
  double carried_radius = 0.045;
  // The iLQR's cost on the change of joint velocities between knots (IlqrOptions): plans the
  // controller can follow under Franka's acceleration and jerk limits, and that can be sped up.
  double smoothness_weight = 0.5;
  // Off by default (SPEC: knots at dt, the thesis's horizons). On: every feasible plan is retimed
  // on its path (fruitpack::retimePath) to the shortest time within limit_fraction of the
  // description's joint velocity, acceleration and jerk limits, its TCP within retime_tcp_speed,
  // and on a grasp's and a push's straight lines (where the hand meets fruit) within
  // approach_speed; knots retime_dt apart.
  bool retime = false;
  double limit_fraction = 0.6;
  double retime_dt = 0.02;        // s
  double retime_tcp_speed = 1.0;  // m/s
  double approach_speed = 0.05;   // m/s
};

// The MotionOptions fields fruitpack.yaml's motion section sets, by their names there: the one
// list the parameter-server loader (fruitpack_motion) and the Python core (MotionOptions.update)
// read them by. The rest follow from elsewhere (clearanceHeight, the gripper's opening) or are
// the planner's own tuning. `visit(name, field)` for each; Options may be const.
template <typename Options, typename Visitor>
void forEachConfiguredField(Options& o, Visitor&& visit) {
  visit("dt", o.dt);
  visit("z_offset", o.z_offset);
  visit("grasp_horizon", o.grasp_horizon);
  visit("dispose_horizon", o.dispose_horizon);
  visit("viewpoint_horizon", o.viewpoint_horizon);
  visit("return_horizon", o.return_horizon);
  visit("push_horizon", o.push_horizon);
  visit("feasibility_threshold", o.feasibility_threshold);
  visit("escape_knots", o.escape_knots);
  visit("straight_segments", o.straight_segments);
  visit("line_tolerance", o.line_tolerance);
  visit("carried_radius", o.carried_radius);
  visit("smoothness_weight", o.smoothness_weight);
  visit("retime", o.retime);
  visit("limit_fraction", o.limit_fraction);
  visit("retime_dt", o.retime_dt);
  visit("retime_tcp_speed", o.retime_tcp_speed);
  visit("approach_speed", o.approach_speed);
}

// A held fruit as a sphere about the TCP, checked from a knot on.
struct CarriedObject {
  double radius = 0.0;
  int from_knot = 0;
  int until_knot = -1;  // < 0: to the plan's end
};

// A part of a plan that must follow a straight line, knots first..last.
struct LineSegment {
  int first = 0;
  int last = 0;
  Eigen::Isometry3d from = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d to = Eigen::Isometry3d::Identity();
};

struct MotionPlan {
  TrajectoryType type = TrajectoryType::Viewpoint;
  IlqrResult ilqr;
  bool feasible = false;
  bool reached = false;  // final position error under the threshold (SPEC's feasibility),
                         // whatever else (a collision, a crooked line) refused the plan
  std::string reason;    // why not feasible (empty when feasible)
  std::optional<Collision> collision;
  std::vector<int> keypoint_steps;  // the via points and the goal (not the line knots)
  std::vector<LineSegment> lines;
  double line_deviation = 0.0;  // m: the largest TCP distance from its line at a knot
  double dt = 0.0;              // s between knots when executed (options' dt, or less when
                                // retimed); the controls are joint velocities at this dt
  // Retiming (MotionOptions::retime): whether the plan was retimed, its duration as planned, why
  // not when it was not, and the retimed knots' peaks as shares of the description's limits
  // (1 = at the limit) and of the TCP's acceleration bound.
  bool retimed = false;
  double planned_duration = 0.0;  // s
  std::string retime_note;
  double peak_velocity = 0.0, peak_acceleration = 0.0, peak_jerk = 0.0, peak_tcp_acceleration = 0.0;
};

// The description's joint acceleration and jerk limits (panda_kinematics.yaml; the velocity
// limits come with the URDF), for retiming. Zero: not given, and no plan is retimed.
struct JointDynamicsLimits {
  ArmVector acceleration_max = ArmVector::Zero();
  ArmVector jerk_max = ArmVector::Zero();
};

// The four trajectories of the picking loop (thesis 3.4.1) over the iLQR planner, each
// checked against the workcell at every knot and between knots. Targets are panda_hand_tcp
// poses (SPEC grasp convention) except viewpoints, which are poses of the camera's optical
// frame. A plan is feasible when its final end-effector position error is below the
// feasibility threshold and it collides with nothing.
class MotionPlanner {
 public:
  MotionPlanner(const std::string& urdf_xml, const Eigen::Isometry3d& tcp_to_camera, std::vector<WorldBox> world,
                MotionOptions options = {}, IlqrOptions ilqr = {}, JointDynamicsLimits limits = {});
  MotionPlanner(const MotionPlanner&) = delete;  // the planner refers to its own kinematics
  MotionPlanner& operator=(const MotionPlanner&) = delete;

  MotionPlan viewpoint(const JointVector& q0, const Eigen::Isometry3d& camera_pose) const;
  // `opening`: the fingers' opening during the approach (the loop opens them to the grasp's width
  // first), for the collision check; 0: fully open (options().gripper_opening).
  MotionPlan grasp(const JointVector& q0, const Eigen::Isometry3d& grasp_pose, double opening = 0.0) const;
  // `opening`: the fingers' opening while they carry the fruit (the grip's width); 0: fully open.
  // `carried_acceleration` (m/s^2): a retimed dispose keeps the TCP's acceleration within it, so
  // that the held fruit does not slip (its friction's bound; infinity: none).
  MotionPlan dispose(const JointVector& q0, const Eigen::Isometry3d& grasp_pose, const Eigen::Isometry3d& cell_pose,
                     double opening = 0.0, double carried_acceleration = std::numeric_limits<double>::infinity()) const;
  MotionPlan returnToView(const JointVector& q0, const Eigen::Isometry3d& cell_pose,
                          const Eigen::Isometry3d& camera_pose) const;
  // A push with the fingers closed (a nudge of a fruit away from a crate wall): down from
  // above `start` (backOff) to `start` and on to `end`, both straight, `end` as the goal.
  MotionPlan push(const JointVector& q0, const Eigen::Isometry3d& start, const Eigen::Isometry3d& end) const;

  // The pose z_offset back along the gripper's z (approach) axis, or further, until the TCP
  // is at the clearance height (plus `extra_height`), when the approach comes from above.
  Eigen::Isometry3d backOff(const Eigen::Isometry3d& pose, double extra_height = 0.0) const;

  const RobotKinematics& kinematics() const { return kinematics_; }
  const ArmCollisionChecker& collisionChecker() const { return collision_; }
  ArmCollisionChecker& collisionChecker() { return collision_; }
  const MotionOptions& options() const { return options_; }
  // New horizons, threshold or escape knots (dt stays); the reason when refused, else empty.
  std::string setOptions(const MotionOptions& options);
  static std::string checkOptions(const MotionOptions& options);
  const Eigen::Isometry3d& tcpToCamera() const { return tcp_to_camera_; }

 private:
  // A plan refused for an opening outside [0, gripper_opening], none when it is inside.
  std::optional<MotionPlan> refuseOpening(TrajectoryType type, double opening) const;
  MotionPlan run(TrajectoryType type, const JointVector& q0, int horizon, std::vector<PoseKeypoint> keypoints,
                 std::vector<LineSegment> lines = {}, CarriedObject carried = {}, double opening = 0.0,
                 double carried_acceleration = std::numeric_limits<double>::infinity()) const;
  // A feasible plan retimed in place (MotionOptions::retime), or left as planned with a note.
  void retime(MotionPlan& plan, double carried_acceleration) const;
  // The line's knots strictly between its ends as keypoints (the ends are via points or goals).
  void addLineKeypoints(const LineSegment& line, std::vector<PoseKeypoint>& keypoints) const;
  double lineDeviation(const std::vector<ArmVector>& states, const std::vector<LineSegment>& lines) const;
  // The TCP at q0, none when q0 is not 7 finite values (the iLQR then refuses the plan).
  std::optional<Eigen::Isometry3d> tcpAt(const JointVector& q0) const;
  // The TCP pose moved by the back-off of `reference` (a lift along the grasp's approach axis
  // that starts where the hand is, not where it was asked to be).
  Eigen::Isometry3d liftFrom(const Eigen::Isometry3d& tcp, const Eigen::Isometry3d& reference,
                             double extra_height = 0.0) const;
  // The TCP pose raised vertically by z_offset, or up to the clearance height (plus
  // `extra_height`) where that is higher: a dispose's second choice of lift.
  Eigen::Isometry3d liftUp(const Eigen::Isometry3d& tcp, double extra_height) const;
  // A hand below the clearance height pointing down (an approach cut short) first backs out
  // straight along its approach axis, over the first third of a viewpoint plan.
  bool startsLow(const Eigen::Isometry3d& tcp) const;
  // Whether the TCP is within start_tolerance of `pose` (a dispose from its grasp, a return
  // from its cell): then the lift or retreat starts straight from where the hand is.
  bool startsAt(const Eigen::Isometry3d& tcp, const Eigen::Isometry3d& pose) const;
  PoseKeypoint via(int step, const Eigen::Isometry3d& target) const;
  PoseKeypoint goal(int step, const Eigen::Isometry3d& target) const;

  RobotKinematics kinematics_;
  Eigen::Isometry3d tcp_to_camera_;
  ArmCollisionChecker collision_;
  MotionOptions options_;
  IlqrPlanner planner_;
  JointDynamicsLimits limits_;
};

}  // namespace fruitpack
