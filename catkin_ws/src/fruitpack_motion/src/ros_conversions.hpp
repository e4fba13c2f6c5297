#pragma once
// Message <-> core conversions and parameter loading shared by the motion nodes.
#include <fruitpack_msgs/JointPlan.h>
#include <geometry_msgs/Pose.h>
#include <geometry_msgs/TransformStamped.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "fruitpack/ilqr_planner.hpp"
#include "fruitpack/joint_velocity_controller.hpp"
#include "fruitpack/motion_planner.hpp"
#include "fruitpack/workcell.hpp"

namespace fruitpack_ros {

inline Eigen::Isometry3d toEigen(const geometry_msgs::TransformStamped& t) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.translation() << t.transform.translation.x, t.transform.translation.y, t.transform.translation.z;
  out.linear() =
      Eigen::Quaterniond(t.transform.rotation.w, t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z)
          .normalized()
          .toRotationMatrix();
  return out;
}

inline bool toEigen(const geometry_msgs::Pose& p, Eigen::Isometry3d& out) {
  const Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  const Eigen::Vector3d t(p.position.x, p.position.y, p.position.z);
  if (!t.allFinite() || !q.coeffs().allFinite() || q.norm() < 1e-6) return false;
  out = Eigen::Isometry3d::Identity();
  out.translation() = t;
  out.linear() = q.normalized().toRotationMatrix();
  return true;
}

inline bool toJoints(const std::vector<double>& v, fruitpack::JointVector& q, std::string& why) {
  if (v.size() != 7) {
    why = "expected 7 joint values, got " + std::to_string(v.size());
    return false;
  }
  q = Eigen::Map<const Eigen::VectorXd>(v.data(), 7);
  if (!q.allFinite()) {
    why = "joint values must be finite";
    return false;
  }
  return true;
}

// The arm's joints of a JointState, by name (the message may also carry the fingers).
inline bool armJoints(const sensor_msgs::JointState& msg, const std::vector<std::string>& names,
                      fruitpack::JointVector& q, std::string& why) {
  q.resize(static_cast<Eigen::Index>(names.size()));
  for (std::size_t j = 0; j < names.size(); ++j) {
    std::size_t k = j;
    if (k >= msg.name.size() || msg.name[k] != names[j]) {
      k = static_cast<std::size_t>(std::find(msg.name.begin(), msg.name.end(), names[j]) - msg.name.begin());
    }
    if (k >= msg.name.size() || k >= msg.position.size()) {
      why = "joint state lacks " + names[j];
      return false;
    }
    q[static_cast<Eigen::Index>(j)] = msg.position[k];
  }
  if (!q.allFinite()) {
    why = "joint state is not finite";
    return false;
  }
  return true;
}

inline fruitpack_msgs::JointPlan toMsg(const fruitpack::IlqrResult& r, double dt) {
  fruitpack_msgs::JointPlan m;
  m.dt = dt;
  m.knots = static_cast<int>(r.controls.size());
  for (const auto& x : r.states) m.states.insert(m.states.end(), x.data(), x.data() + 7);
  for (const auto& u : r.controls) m.controls.insert(m.controls.end(), u.data(), u.data() + 7);
  for (const auto& k : r.gains) {
    const Eigen::Matrix<double, 7, 7, Eigen::RowMajor> row = k;
    m.gains.insert(m.gains.end(), row.data(), row.data() + 49);
  }
  return m;
}

inline bool fromMsg(const fruitpack_msgs::JointPlan& m, fruitpack::ReferencePlan& p, std::string& why) {
  const auto n = static_cast<std::size_t>(std::max(m.knots, 0));
  if (n == 0 || m.states.size() != 7 * (n + 1) || m.controls.size() != 7 * n ||
      !(m.gains.empty() || m.gains.size() == 49 * n)) {
    why = "plan arrays do not match its knot count";
    return false;
  }
  p = fruitpack::ReferencePlan{};
  p.dt = m.dt;
  for (std::size_t t = 0; t <= n; ++t) p.states.emplace_back(Eigen::Map<const fruitpack::ArmVector>(&m.states[7 * t]));
  for (std::size_t t = 0; t < n; ++t)
    p.controls.emplace_back(Eigen::Map<const fruitpack::ArmVector>(&m.controls[7 * t]));
  for (std::size_t t = 0; t < n && !m.gains.empty(); ++t) {
    p.gains.emplace_back(Eigen::Map<const Eigen::Matrix<double, 7, 7, Eigen::RowMajor>>(&m.gains[49 * t]));
  }
  return true;
}

inline std::vector<double> requireVector(const ros::NodeHandle& nh, const std::string& name, std::size_t n) {
  std::vector<double> v;
  if (!nh.getParam(name, v) || v.size() != n) {
    throw std::runtime_error("parameter " + name + " needs " + std::to_string(n) + " numbers");
  }
  return v;
}

inline double requireDouble(const ros::NodeHandle& nh, const std::string& name) {
  double v;
  if (!nh.getParam(name, v)) throw std::runtime_error("parameter " + name + " is not set");
  return v;
}

// workcell.yaml loaded under `ns`.
inline fruitpack::WorkcellGeometry loadWorkcell(const ros::NodeHandle& nh, const std::string& ns) {
  fruitpack::WorkcellGeometry g;
  auto v3 = [&](const std::string& n) {
    const auto v = requireVector(nh, ns + "/" + n, 3);
    return Eigen::Vector3d(v[0], v[1], v[2]);
  };
  auto v2 = [&](const std::string& n) {
    const auto v = requireVector(nh, ns + "/" + n, 2);
    return Eigen::Vector2d(v[0], v[1]);
  };
  g.table_center = v3("table/center");
  g.table_size = v3("table/size");
  g.crate_center = v2("crate/center");
  g.crate_inner_size = v3("crate/inner_size");
  g.crate_wall = requireDouble(nh, ns + "/crate/wall_thickness");
  g.crate_floor = requireDouble(nh, ns + "/crate/floor_thickness");
  double yaw_deg = 0.0;  // absent: the crate in its fixture; set once the crate is measured
  nh.getParam(ns + "/crate/yaw_deg", yaw_deg);
  g.crate_yaw = yaw_deg * M_PI / 180.0;
  g.tray_center = v2("tray/center");
  g.tray_yaw = requireDouble(nh, ns + "/tray/yaw");
  int rows = 0, cols = 0;
  nh.getParam(ns + "/tray/rows", rows);
  nh.getParam(ns + "/tray/cols", cols);
  g.tray_rows = rows;
  g.tray_cols = cols;
  g.tray_pitch = requireDouble(nh, ns + "/tray/cell_pitch");
  g.tray_plate = requireDouble(nh, ns + "/tray/plate_thickness");
  g.tray_rim_height = requireDouble(nh, ns + "/tray/rim_height");
  if (nh.hasParam(ns + "/reject_bin")) {  // absent: a cell without one (no grading)
    g.reject_center = v2("reject_bin/center");
    g.reject_inner_size = v3("reject_bin/inner_size");
    g.reject_wall = requireDouble(nh, ns + "/reject_bin/wall_thickness");
    g.reject_floor = requireDouble(nh, ns + "/reject_bin/floor_thickness");
  }
  return g;
}

// fruitpack.yaml's motion section under `ns`: its configured fields
// (fruitpack::forEachConfiguredField); a field not on the server keeps its default, one of
// the wrong type is an error (a silent default would hide a typo in the YAML).
inline fruitpack::MotionOptions loadMotionOptions(const ros::NodeHandle& nh, const std::string& ns) {
  fruitpack::MotionOptions o;
  fruitpack::forEachConfiguredField(o, [&](const char* name, auto& field) {
    const std::string key = ns + "/" + name;
    if (nh.hasParam(key) && !nh.getParam(key, field)) throw std::runtime_error(key + " has the wrong type");
  });
  return o;
}

}  // namespace fruitpack_ros
