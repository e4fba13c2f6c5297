// collision_scoring_node (rt machine): /fruitpack/score_grasps counts the scene points in the
// gripper's boxes for each grasp candidate (thesis 3.3). The gripper's geometry comes from
// gripper.yaml on the parameter server (~gripper, loaded by grasping.launch); the work is
// fruitpack::GripperCollisionScorer.
#include <diagnostic_updater/diagnostic_updater.h>
#include <fruitpack_msgs/ScoreGrasps.h>
#include <ros/ros.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include <Eigen/Geometry>
#include <atomic>
#include <chrono>
#include <memory>
#include <string>

#include "fruitpack/gripper_collision.hpp"

namespace {

double need(const ros::NodeHandle& nh, const std::string& key) {
  double v = 0.0;
  if (!nh.getParam(key, v)) throw std::runtime_error("parameter " + nh.resolveName(key) + " is not set");
  return v;
}

fruitpack::HandBox boxParam(const ros::NodeHandle& nh, const std::string& key) {
  std::vector<double> c, s;
  if (!nh.getParam(key + "/center", c) || !nh.getParam(key + "/size", s) || c.size() != 3 || s.size() != 3)
    throw std::runtime_error("parameter " + nh.resolveName(key) + " needs center and size (3 each)");
  fruitpack::HandBox b;
  b.center = Eigen::Vector3d(c[0], c[1], c[2]);
  b.size = Eigen::Vector3d(s[0], s[1], s[2]);
  return b;
}

fruitpack::GripperGeometry gripperFromParams(const ros::NodeHandle& nh) {
  fruitpack::GripperGeometry g;
  g.max_opening = need(nh, "max_opening");
  g.finger_mount_z = need(nh, "finger_mount_z");
  g.finger_length = need(nh, "finger/length");
  g.finger_width = need(nh, "finger/width");
  g.finger_thickness = need(nh, "finger/thickness");
  g.pad_thickness = need(nh, "finger/pad_thickness");
  g.pad_length = need(nh, "finger/pad_length");
  g.hand_box = boxParam(nh, "hand_box");
  g.camera_housing = boxParam(nh, "camera_housing");
  return g;
}

class CollisionScoringNode {
 public:
  explicit CollisionScoringNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : scorer_(gripperFromParams(ros::NodeHandle(pnh, "gripper"))) {
    service_ = nh.advertiseService("fruitpack/score_grasps", &CollisionScoringNode::score, this);
    ROS_INFO("collision_scoring: ready (TCP %.4f m below the hand)", scorer_.geometry().tcpZ());
    // /diagnostics every 0.5 s of wall time: requests scored and refused, the last one's time
    diagnostics_.setHardwareID("collision_scoring");
    diagnostics_.add("requests", [this](diagnostic_updater::DiagnosticStatusWrapper& stat) {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "%llu scored, %llu refused",
                    static_cast<unsigned long long>(scored_.load()), static_cast<unsigned long long>(refused_.load()));
      stat.add("last request ms", last_ms_.load());
    });
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) { diagnostics_.force_update(); });
  }

 private:
  bool score(fruitpack_msgs::ScoreGrasps::Request& req, fruitpack_msgs::ScoreGrasps::Response& res) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool answered = scoreRequest(req, res);
    (res.success ? scored_ : refused_)++;
    last_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return answered;
  }

  bool scoreRequest(fruitpack_msgs::ScoreGrasps::Request& req, fruitpack_msgs::ScoreGrasps::Response& res) {
    const auto& cloud = req.cloud;
    const std::size_t n = static_cast<std::size_t>(cloud.width) * cloud.height;
    bool has_xyz = false;
    for (const auto& f : cloud.fields) has_xyz = has_xyz || f.name == "x";
    if (n > 0 && !has_xyz) return fail(res, "the cloud has no x, y, z fields");
    if (req.openings.size() != req.grasps.size()) return fail(res, "one opening per grasp is needed");
    if (!req.target.empty() && req.target.size() != n) return fail(res, "target flags must match the cloud's points");
    std::vector<Eigen::Vector3f> points;
    points.reserve(n);
    if (n > 0) {
      sensor_msgs::PointCloud2ConstIterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
      for (std::size_t i = 0; i < n; ++i, ++x, ++y, ++z) points.emplace_back(*x, *y, *z);
    }
    std::vector<Eigen::Isometry3d> grasps;
    for (const auto& p : req.grasps) {
      const Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
      if (!std::isfinite(q.norm()) || std::abs(q.norm() - 1.0) > 1e-3)
        return fail(res, "a grasp orientation is not a unit quaternion");
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = q.normalized().toRotationMatrix();
      T.translation() << p.position.x, p.position.y, p.position.z;
      grasps.push_back(T);
    }
    try {
      const auto counts = scorer_.score(grasps, req.openings, points, req.target);
      for (const auto& c : counts) {
        res.body.push_back(c.body);
        res.finger.push_back(c.finger);
        res.collateral.push_back(c.collateral);
      }
    } catch (const std::exception& e) {
      return fail(res, e.what());
    }
    res.success = true;
    res.message = std::to_string(grasps.size()) + " grasps scored on " + std::to_string(points.size()) + " points";
    return true;
  }

  static bool fail(fruitpack_msgs::ScoreGrasps::Response& res, const std::string& why) {
    res.success = false;
    res.message = why;
    ROS_WARN("collision_scoring: request refused: %s", why.c_str());
    return true;
  }

  fruitpack::GripperCollisionScorer scorer_;
  ros::ServiceServer service_;
  diagnostic_updater::Updater diagnostics_;
  ros::WallTimer diagnostics_timer_;
  std::atomic<uint64_t> scored_{0}, refused_{0};
  std::atomic<double> last_ms_{0.0};
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "collision_scoring");
  ros::NodeHandle nh, pnh("~");
  try {
    CollisionScoringNode node(nh, pnh);
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("collision_scoring: %s", e.what());
    return 1;
  }
  return 0;
}
