// The sim node's lockstep traffic in C++: /joint_states out and the controller's stamped command
// in, 1 kHz each, and the hand's external wrench (franka_state_controller's F_ext) that the
// controller's contact guard reads within milliseconds. The sim node is Python; through rospy each step's
// publish, the wake-up of the subscriber thread and the hand-over of the GIL between the two cost
// several times the physics step, and the sim ran near real time. Here the Python thread calls
// publishState() and waitForCommand() with the GIL released, and runs the command callback itself
// while it waits: a spinner thread would be one more wake-up per step, and on a loaded machine
// each wake-up can take longer than the step.
//
// The bridge is a second ROS node inside the sim's process (<sim node>_io): it lives and dies
// with the sim, and publishes under the same topic names the sim always used. /clock and the
// decimated joint states stay in rospy: a roscpp publisher cannot turn Nagle's algorithm off for
// subscribers that do not ask (rospy's /clock subscription does not), and batched clock ticks
// slowed every wait on sim time in the pipeline.

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <geometry_msgs/WrenchStamped.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include <chrono>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace py = pybind11;

namespace fruitpack_sim {

class LockstepBridge {
 public:
  LockstepBridge(const std::string& node_name, const std::string& ns, const std::vector<std::string>& joint_names) {
    if (ros::isInitialized()) throw std::runtime_error("LockstepBridge: roscpp is already initialised in this process");
    std::map<std::string, std::string> remappings;
    if (!ns.empty()) remappings["__ns"] = ns;
    // rospy owns SIGINT; roscpp logs to /rosout like any node.
    ros::init(remappings, node_name, ros::init_options::NoSigintHandler);
    nh_ = std::make_unique<ros::NodeHandle>();
    nh_->setCallbackQueue(&command_queue_);
    state_.name = joint_names;
    const ros::TransportHints no_delay = ros::TransportHints().tcpNoDelay();
    joint_pub_ = nh_->advertise<sensor_msgs::JointState>("joint_states", 1);
    wrench_pub_ = nh_->advertise<geometry_msgs::WrenchStamped>("franka_state_controller/F_ext", 1);
    command_sub_ = nh_->subscribe<sensor_msgs::JointState>(
        "joint_velocity_controller/command_stamped", 1,
        [this](const sensor_msgs::JointState::ConstPtr& msg) { onCommand(*msg); }, ros::VoidConstPtr(), no_delay);
    // The global queue (roscpp's own /clock subscription, the logger services) has a thread;
    // the command subscription's queue is called by the thread that waits (waitForCommand).
    spinner_ = std::make_unique<ros::AsyncSpinner>(1);
    spinner_->start();
  }

  ~LockstepBridge() { shutdown(); }

  // Publishes the arm's state at stamp (secs, nsecs) on /joint_states; from now on
  // waitForCommand() waits for the command computed from it.
  void publishState(uint32_t secs, uint32_t nsecs, const std::vector<double>& position,
                    const std::vector<double>& velocity, const std::vector<double>& effort) {
    const std::size_t n = state_.name.size();
    if (position.size() != n || velocity.size() != n || effort.size() != n)
      throw std::invalid_argument("LockstepBridge.publish_state: expected " + std::to_string(n) + " values each");
    state_.header.stamp = ros::Time(secs, nsecs);
    state_.position = position;
    state_.velocity = velocity;
    state_.effort = effort;
    awaited_ = state_.header.stamp;
    answered_ = false;
    joint_pub_.publish(state_);
  }

  // Publishes the estimated external wrench (force N, torque Nm, in `frame`) at stamp.
  void publishWrench(uint32_t secs, uint32_t nsecs, const std::string& frame, const std::vector<double>& force,
                     const std::vector<double>& torque) {
    if (force.size() != 3 || torque.size() != 3)
      throw std::invalid_argument("LockstepBridge.publish_wrench: expected 3 force and 3 torque values");
    geometry_msgs::WrenchStamped w;
    w.header.stamp = ros::Time(secs, nsecs);
    w.header.frame_id = frame;
    w.wrench.force.x = force[0];
    w.wrench.force.y = force[1];
    w.wrench.force.z = force[2];
    w.wrench.torque.x = torque[0];
    w.wrench.torque.y = torque[1];
    w.wrench.torque.z = torque[2];
    wrench_pub_.publish(w);
  }

  // Waits up to timeout_s of wall time for the command stamped with the last published state.
  bool waitForCommand(double timeout_s) {
    using Clock = std::chrono::steady_clock;
    const auto deadline =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    while (!answered_) {
      const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
      if (left <= 0.0) break;
      command_queue_.callAvailable(ros::WallDuration(left));
    }
    return answered_;
  }

  // The commands (joint velocities) received since the last call, oldest first.
  std::vector<std::vector<double>> takeCommands() {
    command_queue_.callAvailable(ros::WallDuration(0));
    std::vector<std::vector<double>> out;
    out.swap(pending_);
    return out;
  }

  int commandPublishers() const { return static_cast<int>(command_sub_.getNumPublishers()); }

  void shutdown() {
    if (spinner_) spinner_->stop();
    spinner_.reset();
    command_sub_.shutdown();
    joint_pub_.shutdown();
    wrench_pub_.shutdown();
    nh_.reset();
    if (ros::isStarted()) ros::shutdown();
  }

 private:
  // Called only from the Python thread's waitForCommand() and takeCommands(): no lock needed.
  void onCommand(const sensor_msgs::JointState& msg) {
    // A backlog is never needed: the driver holds only the latest command.
    if (pending_.size() >= kMaxPending) pending_.erase(pending_.begin());
    pending_.push_back(msg.velocity);
    if (msg.header.stamp == awaited_) answered_ = true;
  }

  static constexpr std::size_t kMaxPending = 16;
  ros::CallbackQueue command_queue_;
  std::unique_ptr<ros::NodeHandle> nh_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;
  ros::Publisher joint_pub_, wrench_pub_;
  ros::Subscriber command_sub_;
  sensor_msgs::JointState state_;
  ros::Time awaited_;
  bool answered_ = false;
  std::vector<std::vector<double>> pending_;
};

}  // namespace fruitpack_sim

PYBIND11_MODULE(fruitpack_sim_bridge, m) {
  m.doc() = "The sim node's lockstep traffic (joint states out, stamped commands in) in roscpp";
  using fruitpack_sim::LockstepBridge;
  using release = py::call_guard<py::gil_scoped_release>;
  py::class_<LockstepBridge>(m, "LockstepBridge")
      .def(py::init<const std::string&, const std::string&, const std::vector<std::string>&>(), py::arg("node_name"),
           py::arg("namespace"), py::arg("joint_names"))
      .def("publish_state", &LockstepBridge::publishState, py::arg("secs"), py::arg("nsecs"), py::arg("position"),
           py::arg("velocity"), py::arg("effort"), release())
      .def("publish_wrench", &LockstepBridge::publishWrench, py::arg("secs"), py::arg("nsecs"), py::arg("frame"),
           py::arg("force"), py::arg("torque"), release())
      .def("wait_for_command", &LockstepBridge::waitForCommand, py::arg("timeout_s"), release())
      .def("take_commands", &LockstepBridge::takeCommands)
      .def("command_publishers", &LockstepBridge::commandPublishers)
      .def("shutdown", &LockstepBridge::shutdown, release());
}
