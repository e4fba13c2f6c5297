// controller_node: the 1 kHz joint-velocity controller of the rt machine. The control law is
// fruitpack::JointVelocityController; this node only drives it. In simulation (lockstep) it
// runs one cycle per /joint_states message and stamps its command with that state's stamp;
// on hardware (realtime) a wall-clock 1 kHz thread runs the cycles. A plan sent with a stop force
// is a guarded move: fruitpack::ContactGuard reads /franka_state_controller/F_ext and ends the
// plan, within the controller's stop bound, once the external force passes it.
#include <actionlib/server/simple_action_server.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <fruitpack_msgs/ControllerStatus.h>
#include <fruitpack_msgs/ExecutePlanAction.h>
#include <geometry_msgs/WrenchStamped.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64MultiArray.h>
#include <sys/mman.h>

#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <mutex>
#include <thread>

#include "fruitpack/contact_guard.hpp"
#include "fruitpack/joint_velocity_controller.hpp"
#include "fruitpack/robot_kinematics.hpp"
#include "ros_conversions.hpp"

namespace {

using fruitpack::ArmVector;
using fruitpack::ControllerMode;
using fruitpack::JointVelocityController;
using Clock = std::chrono::steady_clock;

class LoopStats {
 public:
  void add(double period_ms, double compute_ms, double nominal_ms) {
    periods_.push_back(period_ms);
    compute_.push_back(compute_ms);
    if (period_ms > 2.0 * nominal_ms) ++overruns_;
    ++cycles_;
  }
  void fill(fruitpack_msgs::ControllerStatus& s) {
    auto pct = [](std::vector<double> v, double p) {
      if (v.empty()) return 0.0;
      const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
      std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
      return v[k];
    };
    s.period_p50_ms = pct(periods_, 0.5);
    s.period_p99_ms = pct(periods_, 0.99);
    s.period_max_ms = periods_.empty() ? 0.0 : *std::max_element(periods_.begin(), periods_.end());
    s.compute_p99_ms = pct(compute_, 0.99);
    s.cycles = cycles_;
    s.overruns = overruns_;
    periods_.clear();
    compute_.clear();
  }

 private:
  std::vector<double> periods_, compute_;
  uint64_t cycles_ = 0, overruns_ = 0;
};

fruitpack::ControllerLimits loadLimits(const ros::NodeHandle& nh, const fruitpack::RobotKinematics& kin) {
  fruitpack::ControllerLimits l;
  l.position_min = kin.lowerLimits();
  l.position_max = kin.upperLimits();
  l.velocity_max = kin.velocityLimits();
  const auto a = fruitpack_ros::requireVector(nh, "fruitpack/robot/acceleration_max", 7);
  const auto j = fruitpack_ros::requireVector(nh, "fruitpack/robot/jerk_max", 7);
  l.acceleration_max = Eigen::Map<const ArmVector>(a.data());
  l.jerk_max = Eigen::Map<const ArmVector>(j.data());
  l.position_margin = ros::NodeHandle("~").param("position_margin", 0.02);
  return l;
}

class ControllerNode {
 public:
  ControllerNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : kin_(urdf(nh)),
        controller_(loadLimits(nh, kin_)),
        guard_(pnh.param("contact_state_timeout", 0.05)),
        server_(nh, "fruitpack/execute_plan", [this](const auto& goal) { execute(goal); }, false) {
    const bool sim_time = nh.param("/use_sim_time", false);
    lockstep_ = pnh.param<std::string>("loop", sim_time ? "lockstep" : "realtime") == "lockstep";
    stale_timeout_ = pnh.param("stale_timeout", 0.010);
    stale_wall_timeout_ = pnh.param("stale_wall_timeout", 1.0);
    command_pub_ = nh.advertise<std_msgs::Float64MultiArray>("joint_velocity_controller/command", 1);
    stamped_pub_ = nh.advertise<sensor_msgs::JointState>("joint_velocity_controller/command_stamped", 1);
    status_pub_ = nh.advertise<fruitpack_msgs::ControllerStatus>("fruitpack/controller_status", 1);
    state_sub_ = nh.subscribe<sensor_msgs::JointState>(
        "joint_states", 1, [this](const sensor_msgs::JointStateConstPtr& m) { onState(m); }, ros::VoidConstPtr(),
        ros::TransportHints().tcpNoDelay());
    // franka_state_controller's F_ext (panda_K); its publish_rate bounds the guard's delay.
    wrench_sub_ = nh.subscribe<geometry_msgs::WrenchStamped>(
        "franka_state_controller/F_ext", 1, [this](const geometry_msgs::WrenchStampedConstPtr& m) { onWrench(m); },
        ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
    estop_sub_ = nh.subscribe<std_msgs::Bool>("fruitpack/estop", 1, [this](const std_msgs::BoolConstPtr& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      estop_ = m->data;
      if (estop_) controller_.stop("e-stop");
    });
    // ControllerStatus and /diagnostics every 0.5 s of wall time (the aggregator's stale timeout
    // is 1.5 s)
    diagnostics_.setHardwareID("arm");
    diagnostics_.add("controller", this, &ControllerNode::diagnose);
    status_timer_ = nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) {
      publishStatus();
      diagnostics_.force_update();
    });
    if (lockstep_) {
      // Joint states drive the cycles; this wall-clock watchdog takes over when they stop.
      watchdog_ = nh.createWallTimer(ros::WallDuration(0.001), [this](const ros::WallTimerEvent&) { watchdog(); });
      ROS_INFO(
          "controller: lockstep loop (one cycle per joint state), stale after %.0f ms of sim time or %.1f s of wall "
          "time",
          1000 * stale_timeout_, stale_wall_timeout_);
    } else {
      rt_thread_ = std::thread([this] { realtimeLoop(); });
    }
    server_.start();
  }

  ~ControllerNode() {
    server_.shutdown();  // its execute thread uses the members below
    running_ = false;
    if (rt_thread_.joinable()) rt_thread_.join();
  }

 private:
  static std::string urdf(ros::NodeHandle& nh) {
    std::string text;
    if (!nh.getParam("robot_description", text)) throw std::runtime_error("robot_description is not set");
    return text;
  }

  void onState(const sensor_msgs::JointStateConstPtr& msg) {
    fruitpack::JointVector q;
    std::string why;
    if (!fruitpack_ros::armJoints(*msg, kin_.jointNames(), q, why)) {
      ROS_WARN_THROTTLE(1.0, "controller: dropped a joint state: %s", why.c_str());
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    q_ = q;
    have_state_ = true;
    state_wall_ = Clock::now();
    state_stamp_ = msg->header.stamp;
    if (lockstep_) cycle(msg->header.stamp, true);
  }

  void onWrench(const geometry_msgs::WrenchStampedConstPtr& msg) {
    const auto& f = msg->wrench.force;
    const auto& t = msg->wrench.torque;
    std::lock_guard<std::mutex> lock(mutex_);
    // The guard compares estimate and cycle on one clock: the stamps in lockstep (sim time),
    // the steady clock on hardware (the cycles run on it).
    guard_.observe((fruitpack::Wrench() << f.x, f.y, f.z, t.x, t.y, t.z).finished(),
                   lockstep_ ? msg->header.stamp.toSec() : steadySeconds());
  }

  // One control cycle (mutex held). `stamped`: answer the sim's lockstep with this stamp.
  void cycle(const ros::Time& stamp, bool stamped) {
    const auto t0 = Clock::now();
    const double period = last_cycle_ ? std::chrono::duration<double>(t0 - *last_cycle_).count() : 0.001;
    const double control_period = lockstep_ && stamped && last_stamp_ > 0.0 ? stamp.toSec() - last_stamp_ : 0.001;
    last_stamp_ = stamp.toSec();
    if (controller_.mode() == ControllerMode::Tracking && controller_.progress() * plan_knots_ >= guard_from_knot_) {
      const std::string why = guard_.check(lockstep_ ? stamp.toSec() : steadySeconds());
      if (!why.empty()) controller_.stop(why);
    }
    // The limiter's period: the control time since the last cycle, kept to [0.5, 2] ms so a
    // jump in stamps (a missed step, a reset) cannot let the command jump with it.
    const ArmVector v = controller_.update(stamp.toSec(), q_, std::clamp(control_period, 0.0005, 0.002));
    std_msgs::Float64MultiArray cmd;
    cmd.data.assign(v.data(), v.data() + 7);
    command_pub_.publish(cmd);
    if (stamped) {
      sensor_msgs::JointState s;
      s.header.stamp = stamp;
      s.name = kin_.jointNames();
      s.velocity = cmd.data;
      stamped_pub_.publish(s);
    }
    const double compute_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (last_cycle_) stats_.add(1000.0 * period, compute_ms, 1.0);
    last_cycle_ = t0;
  }

  // In lockstep the arm moves only while the sim steps, and the sim's clock runs on when its
  // joint states stop: states are stale once that clock is stale_timeout past the last one.
  // A sim that stalls (a loaded machine) stops its clock and its arm alike, which is no
  // reason to stop; a sim silent for stale_wall_timeout of wall time is taken for dead.
  // (Called with mutex_ held.)
  bool statesStale() const {
    const double wall_age = std::chrono::duration<double>(Clock::now() - state_wall_).count();
    if (!lockstep_) return wall_age > stale_timeout_;
    return (ros::Time::now() - state_stamp_).toSec() > stale_timeout_ || wall_age > stale_wall_timeout_;
  }

  void watchdog() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!have_state_) return;
    const double wall_age = std::chrono::duration<double>(Clock::now() - state_wall_).count();
    const double sim_age = (ros::Time::now() - state_stamp_).toSec();
    if (!statesStale()) return;
    if (controller_.mode() == ControllerMode::Tracking) {
      controller_.stop("stale joint states");
      ++stale_stops_;
      ROS_WARN("controller: joint states stale for %.1f ms (%.1f ms of wall time): stopping",
               1000 * (lockstep_ ? sim_age : wall_age), 1000 * wall_age);
    }
    if (controller_.lastCommand().cwiseAbs().maxCoeff() > 0.0) {
      last_stamp_ += 0.001;  // ramp down on the wall clock, 1 ms of control time per cycle
      cycle(ros::Time(last_stamp_), true);
    }
  }

  void realtimeLoop() {
    bool rt = std::ifstream("/sys/kernel/realtime").good();
    if (rt) {
      sched_param sp{};
      sp.sched_priority = 80;
      rt = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0 && mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    }
    if (rt) {
      ROS_INFO("controller: realtime loop at 1 kHz with SCHED_FIFO and locked memory");
    } else {
      ROS_WARN("controller: no PREEMPT_RT kernel (or no permission): 1 kHz loop without real-time priority");
    }
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    while (running_ && ros::ok()) {
      next.tv_nsec += 1000000;
      if (next.tv_nsec >= 1000000000) {
        next.tv_nsec -= 1000000000;
        ++next.tv_sec;
      }
      timespec now{};
      clock_gettime(CLOCK_MONOTONIC, &now);
      if (now.tv_sec > next.tv_sec || (now.tv_sec == next.tv_sec && now.tv_nsec > next.tv_nsec)) {
        next = now;  // behind after an overrun: start afresh rather than run cycles back to back
      }
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
      std::lock_guard<std::mutex> lock(mutex_);
      if (!have_state_) continue;
      const double age = std::chrono::duration<double>(Clock::now() - state_wall_).count();
      if (age > stale_timeout_ && controller_.mode() == ControllerMode::Tracking) {
        controller_.stop("stale joint states");
        ++stale_stops_;
      }
      // Control time on the steady clock: a step of the system clock cannot skip or freeze a plan.
      cycle(ros::Time(steadySeconds()), false);
    }
  }

  static double steadySeconds() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

  void execute(const fruitpack_msgs::ExecutePlanGoalConstPtr& goal) {
    fruitpack_msgs::ExecutePlanResult result;
    fruitpack::ReferencePlan plan;
    std::string why;
    if (!fruitpack_ros::fromMsg(goal->plan, plan, why)) {
      result.reason = why;
      server_.setAborted(result, why);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (estop_)
        why = "e-stop is set";
      else if (!have_state_)
        why = "no joint states";
      else if (statesStale())
        why = "joint states are stale";
      else if ((q_ - plan.states.front()).cwiseAbs().maxCoeff() > 0.05)
        why = "the plan does not start at the current joints";
      else
        why = fruitpack::planProblem(plan, controller_.limits());
      if (why.empty()) why = guard_.arm(goal->stop_force);
      plan_knots_ = static_cast<double>(plan.controls.size());
      guard_from_knot_ = std::max(0, goal->stop_force_from_knot);
      // The plan's clock starts at the latest state's stamp (lockstep) or now (realtime).
      if (why.empty()) {
        why = controller_.start(plan, lockstep_ ? last_stamp_ : steadySeconds(),
                                goal->velocity_scaling == 0.0 ? 1.0 : goal->velocity_scaling);  // 0: the default
      }
    }
    if (!why.empty()) {
      result.reason = why;
      std::lock_guard<std::mutex> lock(mutex_);
      guard_.disarm();
      ROS_WARN("controller: plan refused: %s", why.c_str());
      server_.setAborted(result, why);
      return;
    }
    ros::WallRate rate(50.0);
    while (ros::ok()) {
      fruitpack_msgs::ExecutePlanFeedback feedback;
      ControllerMode mode;
      bool finished;
      std::string stop_reason;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        result.contact = guard_.tripped();
        result.contact_force = guard_.tripForce();
        result.stopped_knot = controller_.progress() * plan_knots_;
        if (server_.isPreemptRequested() || !controller_.stopReason().empty() ||
            (controller_.finished() && controller_.mode() == ControllerMode::Idle)) {
          guard_.disarm();  // the plan ends here: the next one arms its own
        }
        mode = controller_.mode();
        finished = controller_.finished();
        stop_reason = controller_.stopReason();
        feedback.progress = controller_.progress();
        feedback.tracking_error = controller_.trackingError();
        result.final_error = (q_ - plan.states.back()).norm();
      }
      if (server_.isPreemptRequested()) {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          controller_.stop("preempted");
        }
        result.reason = "preempted";
        server_.setPreempted(result);
        return;
      }
      if (!stop_reason.empty()) {
        result.reason = stop_reason;
        server_.setAborted(result, stop_reason);
        return;
      }
      if (finished && mode == ControllerMode::Idle) {
        result.success = true;
        server_.setSucceeded(result);
        return;
      }
      server_.publishFeedback(feedback);
      rate.sleep();
    }
  }

  void publishStatus() {
    fruitpack_msgs::ControllerStatus s;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.fill(s);
      s.mode = fruitpack::toString(controller_.mode());
      s.estop = estop_;
      s.stale_stops = stale_stops_;
      s.last_stop_reason = controller_.stopReason();
      s.last_stop_duration_ms = 1000.0 * controller_.lastStopDuration();
      s.last_stop_bound_ms = 1000.0 * controller_.lastStopBound();
    }
    s.header.stamp = ros::Time::now();
    s.loop = lockstep_ ? "lockstep" : "realtime";
    status_pub_.publish(s);
  }

  // The controller's mode, the e-stop, the joint states' watchdog and the loop's timing, as
  // ControllerStatus has them: ERROR on an e-stop or stale states, WARN after a stale stop.
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    fruitpack_msgs::ControllerStatus s;
    bool stale = false, estop = false, have_state = false;
    uint64_t stale_stops = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.fill(s);
      s.mode = fruitpack::toString(controller_.mode());
      s.last_stop_reason = controller_.stopReason();
      have_state = have_state_;
      stale = have_state_ && statesStale();
      estop = estop_;
      stale_stops = stale_stops_;
    }
    if (estop) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "e-stop engaged");
    } else if (!have_state || stale) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, have_state ? "joint states stale" : "no joint states yet");
    } else {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "%s", s.mode.c_str());
    }
    stat.add("mode", s.mode);
    stat.add("loop", lockstep_ ? "lockstep" : "realtime");
    stat.add("stale stops", stale_stops);
    stat.add("last stop reason", s.last_stop_reason);
    stat.add("period p99 ms", s.period_p99_ms);
    stat.add("compute p99 ms", s.compute_p99_ms);
    stat.add("overruns", s.overruns);
  }

  diagnostic_updater::Updater diagnostics_;
  fruitpack::RobotKinematics kin_;
  JointVelocityController controller_;
  fruitpack::ContactGuard guard_;
  actionlib::SimpleActionServer<fruitpack_msgs::ExecutePlanAction> server_;
  ros::Publisher command_pub_, stamped_pub_, status_pub_;
  ros::Subscriber state_sub_, estop_sub_, wrench_sub_;
  ros::WallTimer status_timer_, watchdog_;
  std::thread rt_thread_;
  std::atomic<bool> running_{true};
  std::mutex mutex_;
  bool lockstep_ = true, have_state_ = false, estop_ = false;
  double plan_knots_ = 0.0;  // of the plan being tracked, and the knot its contact guard is armed from
  int guard_from_knot_ = 0;
  double stale_timeout_ = 0.01, stale_wall_timeout_ = 1.0, last_stamp_ = 0.0;
  ros::Time state_stamp_;
  fruitpack::JointVector q_ = fruitpack::JointVector::Zero(7);
  Clock::time_point state_wall_;
  std::optional<Clock::time_point> last_cycle_;
  LoopStats stats_;
  uint64_t stale_stops_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "controller");
  ros::NodeHandle nh, pnh("~");
  try {
    ControllerNode node(nh, pnh);
    ros::AsyncSpinner spinner(3);
    spinner.start();
    ros::waitForShutdown();
  } catch (const std::exception& e) {
    ROS_FATAL("controller: %s", e.what());
    return 1;
  }
  return 0;
}
