// cloud_fusion_node (rt machine): service fruitpack/fuse_views (fruitpack_msgs/FuseViews). Each
// call adds one view's registered cloud (camera frame), moved to world through TF at its stamp,
// its target points labelled from its segmentation, and answers with the pick's views merged,
// in that view's camera frame with a label field; `reset` forgets the earlier views (a new
// pick, so a moved or picked fruit leaves no old points). A malformed request gets success =
// false and why, and adds nothing. Also published: fruitpack/fused_cloud (world, latched).
// The work is fruitpack::CloudFusion; parameters: fruitpack.yaml's perception.voxel_size,
// nbv.fusion_history, nbv.fusion_outlier_neighbours and perception.outlier_radius.
#include <diagnostic_updater/diagnostic_updater.h>
#include <fruitpack_msgs/FuseViews.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_ros/transform_listener.h>

#include <Eigen/Geometry>
#include <atomic>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "fruitpack/cloud_fusion.hpp"

namespace {

using fruitpack::CloudFusion;
using fruitpack::CloudFusionOptions;
using fruitpack::LabelledCloud;

// The x, y, z of a cloud; throws std::runtime_error when it has no float32 x, y, z fields.
std::vector<Eigen::Vector3f> readXyz(const sensor_msgs::PointCloud2& msg) {
  for (const char* name : {"x", "y", "z"}) {
    bool found = false;
    for (const auto& f : msg.fields)
      found = found || (f.name == name && f.datatype == sensor_msgs::PointField::FLOAT32);
    if (!found) throw std::runtime_error(std::string("the cloud has no float32 field '") + name + "'");
  }
  if (msg.data.size() < static_cast<std::size_t>(msg.row_step) * msg.height ||
      msg.row_step < static_cast<std::size_t>(msg.point_step) * msg.width)
    throw std::runtime_error("the cloud's data is shorter than its size");
  std::vector<Eigen::Vector3f> out;
  out.reserve(static_cast<std::size_t>(msg.width) * msg.height);
  sensor_msgs::PointCloud2ConstIterator<float> x(msg, "x"), y(msg, "y"), z(msg, "z");
  for (; x != x.end(); ++x, ++y, ++z) out.emplace_back(*x, *y, *z);
  return out;
}

sensor_msgs::PointCloud2 labelledCloud(const LabelledCloud& c, const std_msgs::Header& header) {
  sensor_msgs::PointCloud2 msg;
  msg.header = header;
  sensor_msgs::PointCloud2Modifier modifier(msg);
  modifier.setPointCloud2Fields(4, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32,
                                "z", 1, sensor_msgs::PointField::FLOAT32, "label", 1, sensor_msgs::PointField::UINT8);
  modifier.resize(c.points.size());
  sensor_msgs::PointCloud2Iterator<float> x(msg, "x"), y(msg, "y"), z(msg, "z");
  sensor_msgs::PointCloud2Iterator<std::uint8_t> label(msg, "label");
  for (std::size_t i = 0; i < c.points.size(); ++i, ++x, ++y, ++z, ++label) {
    *x = c.points[i].x();
    *y = c.points[i].y();
    *z = c.points[i].z();
    *label = c.labels[i];
  }
  msg.is_dense = true;
  return msg;
}

Eigen::Isometry3f toIsometry(const geometry_msgs::TransformStamped& t) {
  return Eigen::Translation3f(t.transform.translation.x, t.transform.translation.y, t.transform.translation.z) *
         Eigen::Quaternionf(t.transform.rotation.w, t.transform.rotation.x, t.transform.rotation.y,
                            t.transform.rotation.z);
}

class CloudFusionNode {
 public:
  CloudFusionNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : listener_(buffer_), fusion_(options(nh)) {
    world_frame_ = pnh.param<std::string>("world_frame", "world");
    fused_pub_ = nh.advertise<sensor_msgs::PointCloud2>("fruitpack/fused_cloud", 1, true);
    service_ = nh.advertiseService("fruitpack/fuse_views", &CloudFusionNode::onFuse, this);
    const auto& o = fusion_.options();
    ROS_INFO("cloud_fusion: voxel %.4f m, %zu views, outliers: %d within %.3f m", o.voxel_size, o.max_views,
             o.outlier_neighbours, o.outlier_radius);
    // /diagnostics every 0.5 s of wall time: requests merged and refused, views kept
    diagnostics_.setHardwareID("cloud_fusion");
    diagnostics_.add("requests", [this](diagnostic_updater::DiagnosticStatusWrapper& stat) {
      std::size_t views = 0;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        views = fusion_.views();
      }
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "%llu merged, %llu refused",
                    static_cast<unsigned long long>(merged_count_.load()),
                    static_cast<unsigned long long>(refused_count_.load()));
      stat.add("views kept", views);
    });
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) { diagnostics_.force_update(); });
  }

 private:
  static CloudFusionOptions options(ros::NodeHandle& nh) {
    CloudFusionOptions o;
    o.voxel_size = nh.param("fruitpack/perception/voxel_size", o.voxel_size);
    o.max_views = static_cast<std::size_t>(nh.param("fruitpack/nbv/fusion_history", static_cast<int>(o.max_views)));
    o.outlier_neighbours = nh.param("fruitpack/nbv/fusion_outlier_neighbours", o.outlier_neighbours);
    o.outlier_radius = nh.param("fruitpack/perception/outlier_radius", o.outlier_radius);
    return o;
  }

  // Why the request cannot be used, or "" with its points (camera frame), intrinsics and ids.
  std::string parse(const fruitpack_msgs::FuseViews::Request& req, std::vector<Eigen::Vector3f>& points,
                    fruitpack::CameraIntrinsics& k, const std::uint8_t*& instances) const {
    const auto& info = req.camera_info;
    k = {static_cast<int>(info.width), static_cast<int>(info.height), info.K[0], info.K[4], info.K[2], info.K[5]};
    if (k.width <= 0 || k.height <= 0 || !(k.fx > 0) || !(k.fy > 0)) return "camera_info has no usable intrinsics";
    if (req.cloud.header.frame_id != info.header.frame_id)
      return "the cloud's frame '" + req.cloud.header.frame_id + "' is not the camera's '" + info.header.frame_id + "'";
    try {
      points = readXyz(req.cloud);
    } catch (const std::runtime_error& e) {
      return std::string("unreadable cloud: ") + e.what();
    }
    for (const auto& p : points)
      if (!p.allFinite()) return "the cloud has non-finite points (a registered cloud has none)";
    const auto& im = req.segmentation.instances;
    if (im.encoding != "mono8" || im.width != info.width || im.height != info.height || im.step != im.width ||
        im.data.size() < static_cast<std::size_t>(im.width) * im.height)
      return "the segmentation is not a mono8 image of the camera's size";
    instances = im.data.data();
    if (req.target_id != 0) {
      bool found = false;
      for (std::size_t i = 0; i < static_cast<std::size_t>(im.width) * im.height && !found; ++i)
        found = instances[i] == req.target_id;
      if (!found) return "unknown target id " + std::to_string(req.target_id);
    }
    return "";
  }

  bool onFuse(fruitpack_msgs::FuseViews::Request& req, fruitpack_msgs::FuseViews::Response& res) {
    std::vector<Eigen::Vector3f> points;
    fruitpack::CameraIntrinsics k;
    const std::uint8_t* instances = nullptr;
    std::string why = parse(req, points, k, instances);
    Eigen::Isometry3f T_world_cam = Eigen::Isometry3f::Identity();
    if (why.empty()) {
      try {
        T_world_cam = toIsometry(buffer_.lookupTransform(world_frame_, req.cloud.header.frame_id,
                                                         req.cloud.header.stamp, ros::Duration(1.0)));
      } catch (const tf2::TransformException& e) {
        why = "no transform from " + req.cloud.header.frame_id + " to " + world_frame_ + ": " + e.what();
      }
    }
    if (!why.empty()) {
      ++refused_count_;
      ROS_WARN("cloud_fusion: request refused: %s", why.c_str());
      res.success = false;
      res.message = why;
      return true;
    }
    const Eigen::Isometry3f T_cam_world = T_world_cam.inverse();
    std::lock_guard<std::mutex> lock(mutex_);
    if (req.reset) {
      fusion_.clear();
      merged_ = LabelledCloud{};
    }
    // The target in this view: the given id, or the instance the target points so far fall on.
    std::uint8_t target = req.target_id;
    if (target == 0 && fusion_.views() > 0) {
      std::vector<Eigen::Vector3f> seen;
      for (std::size_t i = 0; i < merged_.points.size(); ++i)
        if (merged_.labels[i]) seen.push_back(T_cam_world * merged_.points[i]);
      target = fruitpack::dominantInstance(seen, k, instances);
    }
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height), 0);
    for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = target != 0 && instances[i] == target;
    std::vector<std::uint8_t> labels =
        fruitpack::labelsFromMask(points, k, mask.data(), fusion_.options().label_depth_gate);
    for (auto& p : points) p = T_world_cam * p;
    fusion_.add(std::move(points), std::move(labels));
    merged_ = fusion_.fused();
    std_msgs::Header world_header = req.cloud.header;
    world_header.frame_id = world_frame_;
    fused_pub_.publish(labelledCloud(merged_, world_header));
    LabelledCloud fused = merged_;
    std::size_t on_target = 0;
    for (std::size_t i = 0; i < fused.points.size(); ++i) {
      fused.points[i] = T_cam_world * fused.points[i];
      on_target += fused.labels[i];
    }
    res.success = true;
    ++merged_count_;
    res.fused = labelledCloud(fused, req.cloud.header);
    res.target_id = target;
    res.views = static_cast<std::uint32_t>(fusion_.views());
    res.target_points = static_cast<std::uint32_t>(on_target);
    res.message = std::to_string(fused.points.size()) + " points from " + std::to_string(res.views) + " views, " +
                  std::to_string(on_target) + " on target " + std::to_string(target);
    return true;
  }

  tf2_ros::Buffer buffer_;
  tf2_ros::TransformListener listener_;
  std::mutex mutex_;
  CloudFusion fusion_;
  LabelledCloud merged_;  // fusion_'s views merged (world), kept from the last request
  std::string world_frame_;
  ros::Publisher fused_pub_;
  ros::ServiceServer service_;
  diagnostic_updater::Updater diagnostics_;
  ros::WallTimer diagnostics_timer_;
  std::atomic<uint64_t> merged_count_{0}, refused_count_{0};
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "cloud_fusion");
  ros::NodeHandle nh, pnh("~");
  try {
    CloudFusionNode node(nh, pnh);
    ros::spin();
  } catch (const std::invalid_argument& e) {
    ROS_FATAL("cloud_fusion: %s", e.what());
    return 1;
  }
  return 0;
}
