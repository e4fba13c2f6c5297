// cloud_registration_node (rt machine): aligned depth + camera_info -> filtered PointCloud2
// in the camera frame (/fruitpack/cloud) and in world through TF (/fruitpack/cloud_world),
// optionally only inside a region of interest (/fruitpack/cloud_roi, until replaced; zero
// width = the whole image) and, with ~use_mask, only inside the mask of the same stamp
// (/fruitpack/cloud_mask, mono8, non-zero = keep; e.g. one fruit's segment).
// The work is fruitpack::CloudRegistration; every parameter is in dynamic_reconfigure.
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <fruitpack_perception/CloudRegistrationConfig.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/RegionOfInterest.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_ros/transform_listener.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <deque>
#include <memory>
#include <mutex>

#include "fruitpack/cloud_registration.hpp"

namespace {

using fruitpack::CloudRegistration;
using fruitpack::CloudRegistrationOptions;

sensor_msgs::PointCloud2 toCloud(const std::vector<Eigen::Vector3f>& points, const std_msgs::Header& header) {
  sensor_msgs::PointCloud2 msg;
  msg.header = header;
  sensor_msgs::PointCloud2Modifier modifier(msg);
  modifier.setPointCloud2FieldsByString(1, "xyz");
  modifier.resize(points.size());
  sensor_msgs::PointCloud2Iterator<float> x(msg, "x"), y(msg, "y"), z(msg, "z");
  for (const auto& p : points) {
    *x = p.x();
    *y = p.y();
    *z = p.z();
    ++x;
    ++y;
    ++z;
  }
  msg.is_dense = true;
  return msg;
}

class CloudRegistrationNode {
 public:
  CloudRegistrationNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : listener_(buffer_) {
    // Defaults from fruitpack.yaml (/fruitpack/perception), unless set on this node already;
    // the dynamic_reconfigure server starts from the node's parameters.
    for (const char* key : {"voxel_size", "outlier_removal", "outlier_neighbours", "outlier_radius"}) {
      XmlRpc::XmlRpcValue value;
      if (!pnh.hasParam(key) && nh.getParam(std::string("fruitpack/perception/") + key, value))
        pnh.setParam(key, value);
    }
    server_ = std::make_unique<dynamic_reconfigure::Server<fruitpack_perception::CloudRegistrationConfig>>(pnh);
    world_frame_ = pnh.param<std::string>("world_frame", "world");
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("fruitpack/cloud", 1);
    world_pub_ = nh.advertise<sensor_msgs::PointCloud2>("fruitpack/cloud_world", 1);
    info_sub_ = nh.subscribe<sensor_msgs::CameraInfo>("camera/aligned_depth_to_color/camera_info", 1,
                                                      [this](const sensor_msgs::CameraInfoConstPtr& m) {
                                                        std::lock_guard<std::mutex> lock(mutex_);
                                                        info_ = m;
                                                      });
    use_mask_ = pnh.param("use_mask", false);
    depth_sub_ = nh.subscribe<sensor_msgs::Image>("camera/aligned_depth_to_color/image_raw", 1,
                                                  [this](const sensor_msgs::ImageConstPtr& m) { onDepth(m); });
    roi_sub_ = nh.subscribe<sensor_msgs::RegionOfInterest>("fruitpack/cloud_roi", 1,
                                                           [this](const sensor_msgs::RegionOfInterestConstPtr& m) {
                                                             std::lock_guard<std::mutex> lock(mutex_);
                                                             roi_ = *m;
                                                           });
    if (use_mask_)
      mask_sub_ = nh.subscribe<sensor_msgs::Image>("fruitpack/cloud_mask", 5,
                                                   [this](const sensor_msgs::ImageConstPtr& m) { onMask(m); });
    server_->setCallback([this](fruitpack_perception::CloudRegistrationConfig& c, uint32_t) { reconfigure(c); });
    // /diagnostics every 0.5 s of wall time: clouds made and their rate, depth images dropped
    diagnostics_.setHardwareID("camera");
    diagnostics_.add("clouds", this, &CloudRegistrationNode::diagnose);
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) { diagnostics_.force_update(); });
  }

 private:
  void reconfigure(fruitpack_perception::CloudRegistrationConfig& c) {
    CloudRegistrationOptions o;
    o.voxel_size = c.voxel_size;
    o.outlier_removal = c.outlier_removal == "statistical" ? fruitpack::OutlierRemoval::Statistical
                        : c.outlier_removal == "none"      ? fruitpack::OutlierRemoval::None
                                                           : fruitpack::OutlierRemoval::Radius;
    o.outlier_neighbours = c.outlier_neighbours;
    o.outlier_radius = c.outlier_radius;
    o.outlier_std_ratio = c.outlier_std_ratio;
    o.min_depth = c.min_depth;
    o.max_depth = std::max(c.max_depth, c.min_depth + 0.01);
    if (c.median_window % 2 == 0) c.median_window += 1;
    o.median_window = c.median_window;
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      registration_.setOptions(o);
      ROS_INFO("cloud_registration: voxel %.4f m, %s outliers (%d, %.3f m), median %d px", o.voxel_size,
               c.outlier_removal.c_str(), o.outlier_neighbours, o.outlier_radius, o.median_window);
    } catch (const std::invalid_argument& e) {
      ROS_WARN("cloud_registration: parameters refused (%s); keeping the previous ones", e.what());
    }
  }

  // Depth and mask frames pair by stamp, whichever comes second (a few of each are kept).
  static sensor_msgs::ImageConstPtr takeStamp(std::deque<sensor_msgs::ImageConstPtr>& q, const ros::Time& stamp) {
    for (auto it = q.begin(); it != q.end(); ++it)
      if ((*it)->header.stamp == stamp) {
        auto m = *it;
        q.erase(it);
        return m;
      }
    return nullptr;
  }

  static void keep(std::deque<sensor_msgs::ImageConstPtr>& q, const sensor_msgs::ImageConstPtr& m) {
    q.push_back(m);
    while (q.size() > kPending) q.pop_front();
  }

  void onMask(const sensor_msgs::ImageConstPtr& mask) {
    sensor_msgs::ImageConstPtr depth;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      depth = takeStamp(pending_depth_, mask->header.stamp);
      if (!depth) keep(pending_masks_, mask);
    }
    if (depth) process(depth, mask);
  }

  void onDepth(const sensor_msgs::ImageConstPtr& img) {
    if (!use_mask_) return process(img, nullptr);
    sensor_msgs::ImageConstPtr mask;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      mask = takeStamp(pending_masks_, img->header.stamp);
      if (!mask) keep(pending_depth_, img);
    }
    if (mask) process(img, mask);
  }

  // Non-zero where points are kept (mask and ROI), or empty for the whole image; a reason in
  // `problem` when the mask does not fit the depth image.
  std::vector<std::uint8_t> keepMask(const sensor_msgs::Image& depth, const sensor_msgs::ImageConstPtr& mask,
                                     const sensor_msgs::RegionOfInterest& roi, std::string& problem) const {
    const std::size_t w = depth.width, h = depth.height;
    std::vector<std::uint8_t> keep;
    if (mask) {
      if (mask->encoding != "mono8" || mask->width != w || mask->height != h || mask->step != w ||
          mask->data.size() < w * h) {
        problem = "mask is not mono8 of the depth image's size";
        return keep;
      }
      keep.assign(mask->data.begin(), mask->data.begin() + w * h);
    }
    if (roi.width > 0 && roi.height > 0) {
      if (keep.empty()) keep.assign(w * h, 1);
      const std::size_t x0 = std::min<std::size_t>(roi.x_offset, w), y0 = std::min<std::size_t>(roi.y_offset, h);
      const std::size_t x1 = std::min<std::size_t>(x0 + roi.width, w), y1 = std::min<std::size_t>(y0 + roi.height, h);
      for (std::size_t v = 0; v < h; ++v)
        for (std::size_t u = 0; u < w; ++u)
          if (v < y0 || v >= y1 || u < x0 || u >= x1) keep[v * w + u] = 0;
    }
    return keep;
  }

  void process(const sensor_msgs::ImageConstPtr& img, const sensor_msgs::ImageConstPtr& mask) {
    sensor_msgs::CameraInfoConstPtr info;
    CloudRegistration registration;
    sensor_msgs::RegionOfInterest roi;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      info = info_;
      registration = registration_;
      roi = roi_;
    }
    if (!info) {
      ROS_WARN_THROTTLE(5.0, "cloud_registration: no camera_info yet; depth image dropped");
      return;
    }
    const fruitpack::CameraIntrinsics k{
        static_cast<int>(img->width), static_cast<int>(img->height), info->K[0], info->K[4], info->K[2], info->K[5]};
    const std::size_t pixels = static_cast<std::size_t>(img->width) * img->height;
    const bool mm = img->encoding == "16UC1" || img->encoding == "mono16";
    const bool metres = img->encoding == "32FC1";
    const std::size_t bytes = mm ? 2 : 4;
    std::string problem;
    if (!mm && !metres)
      problem = "encoding '" + img->encoding + "' is not 16UC1 (mm) or 32FC1 (m)";
    else if (img->width != info->width || img->height != info->height)
      problem = "size differs from camera_info";
    else if (pixels == 0 || img->step != img->width * bytes || img->data.size() < pixels * bytes)
      problem = "image data does not match its size";
    else if (img->is_bigendian)
      problem = "big-endian images are not supported";
    if (!problem.empty()) {
      ROS_WARN_THROTTLE(2.0, "cloud_registration: depth image dropped: %s", problem.c_str());
      return;
    }
    const std::vector<std::uint8_t> keep = keepMask(*img, mask, roi, problem);
    if (!problem.empty()) {
      ROS_WARN_THROTTLE(2.0, "cloud_registration: frame dropped: %s", problem.c_str());
      return;
    }
    const std::uint8_t* keep_ptr = keep.empty() ? nullptr : keep.data();
    fruitpack::RegisteredCloud cloud;
    try {
      if (mm) {
        std::vector<std::uint16_t> d(pixels);
        std::memcpy(d.data(), img->data.data(), pixels * 2);
        cloud = registration.processMillimetres(d.data(), k, keep_ptr);
      } else {
        std::vector<float> d(pixels);
        std::memcpy(d.data(), img->data.data(), pixels * 4);
        cloud = registration.process(d.data(), k, keep_ptr);
      }
    } catch (const std::exception& e) {
      ROS_WARN_THROTTLE(2.0, "cloud_registration: depth image dropped: %s", e.what());
      ++dropped_;
      return;
    }
    if (!cloud.warning.empty()) ROS_WARN_THROTTLE(2.0, "cloud_registration: %s", cloud.warning.c_str());
    cloud_pub_.publish(toCloud(cloud.points, img->header));
    ++clouds_;
    try {
      const auto t = buffer_.lookupTransform(world_frame_, img->header.frame_id, img->header.stamp, ros::Duration(0.1));
      const Eigen::Isometry3f T =
          (Eigen::Translation3f(t.transform.translation.x, t.transform.translation.y, t.transform.translation.z) *
           Eigen::Quaternionf(t.transform.rotation.w, t.transform.rotation.x, t.transform.rotation.y,
                              t.transform.rotation.z));
      for (auto& p : cloud.points) p = T * p;
      std_msgs::Header h = img->header;
      h.frame_id = world_frame_;
      world_pub_.publish(toCloud(cloud.points, h));
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(5.0, "cloud_registration: no transform to %s: %s", world_frame_.c_str(), e.what());
    }
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    const auto now = std::chrono::steady_clock::now();
    const uint64_t clouds = clouds_.load();
    const double window = std::chrono::duration<double>(now - last_check_).count();
    const double rate = window > 0.0 ? static_cast<double>(clouds - last_clouds_) / window : 0.0;
    last_check_ = now;
    last_clouds_ = clouds;
    // no depth image is normal while the camera is off; dropped ones mean a bad stream
    stat.summaryf(dropped_.load() ? diagnostic_msgs::DiagnosticStatus::WARN : diagnostic_msgs::DiagnosticStatus::OK,
                  "%.1f clouds/s, %llu made, %llu depth images dropped", rate, static_cast<unsigned long long>(clouds),
                  static_cast<unsigned long long>(dropped_.load()));
    bool have_info = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      have_info = static_cast<bool>(info_);
    }
    stat.add("camera_info", have_info ? "received" : "none yet");
  }

  diagnostic_updater::Updater diagnostics_;
  ros::WallTimer diagnostics_timer_;
  std::atomic<uint64_t> clouds_{0}, dropped_{0};
  uint64_t last_clouds_ = 0;
  std::chrono::steady_clock::time_point last_check_ = std::chrono::steady_clock::now();
  std::unique_ptr<dynamic_reconfigure::Server<fruitpack_perception::CloudRegistrationConfig>> server_;
  tf2_ros::Buffer buffer_;
  tf2_ros::TransformListener listener_;
  ros::Publisher cloud_pub_, world_pub_;
  ros::Subscriber info_sub_, depth_sub_, roi_sub_, mask_sub_;
  std::mutex mutex_;
  sensor_msgs::CameraInfoConstPtr info_;
  sensor_msgs::RegionOfInterest roi_;
  bool use_mask_ = false;
  static constexpr std::size_t kPending = 10;
  std::deque<sensor_msgs::ImageConstPtr> pending_depth_, pending_masks_;
  CloudRegistration registration_;
  std::string world_frame_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "cloud_registration");
  ros::NodeHandle nh, pnh("~");
  CloudRegistrationNode node(nh, pnh);
  ros::spin();
  return 0;
}
