// rostest: robot_state_publisher's TF for published joint states equals the core's KDL
// forward kinematics built from the same robot_description, and the hand-eye static
// transform equals the calibration YAML.
#include <geometry_msgs/TransformStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <tf2_ros/transform_listener.h>

#include <random>
#include <string>
#include <vector>

#include "fruitpack/robot_kinematics.hpp"

namespace {

Eigen::Isometry3d toEigen(const geometry_msgs::TransformStamped& t) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.translation() << t.transform.translation.x, t.transform.translation.y, t.transform.translation.z;
  out.linear() =
      Eigen::Quaterniond(t.transform.rotation.w, t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z)
          .toRotationMatrix();
  return out;
}

class TfMatchesKinematics : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string urdf;
    ASSERT_TRUE(nh_.getParam("/robot_description", urdf)) << "robot_description is not set";
    kinematics_ = std::make_unique<fruitpack::RobotKinematics>(urdf);
    publisher_ = nh_.advertise<sensor_msgs::JointState>("/joint_states", 10);
  }

  // Publishes q (and the fingers) and returns TF's pose of the TCP at that message's stamp,
  // which robot_state_publisher stamps its transforms with.
  bool lookupTcpFor(const fruitpack::JointVector& q, Eigen::Isometry3d& pose) {
    sensor_msgs::JointState msg;
    msg.name = kinematics_->jointNames();
    msg.name.push_back("panda_finger_joint1");
    msg.name.push_back("panda_finger_joint2");
    msg.position.assign(q.data(), q.data() + q.size());
    msg.position.push_back(0.02);
    msg.position.push_back(0.02);
    for (int attempt = 0; attempt < 10 && ros::ok(); ++attempt) {
      msg.header.stamp = ros::Time::now();
      publisher_.publish(msg);
      try {
        pose = toEigen(buffer_.lookupTransform("panda_link0", "panda_hand_tcp", msg.header.stamp, ros::Duration(1.0)));
        return true;
      } catch (const tf2::TransformException& e) {
        ROS_INFO("waiting for TF: %s", e.what());
      }
    }
    return false;
  }

  ros::NodeHandle nh_;
  tf2_ros::Buffer buffer_;
  tf2_ros::TransformListener listener_{buffer_};
  ros::Publisher publisher_;
  std::unique_ptr<fruitpack::RobotKinematics> kinematics_;
};

TEST_F(TfMatchesKinematics, TcpFromRobotStatePublisherEqualsCoreFk) {
  std::mt19937 rng(5);
  double worst_pos = 0.0, worst_rot = 0.0;
  for (int k = 0; k < 5; ++k) {
    fruitpack::JointVector q(kinematics_->numJoints());
    for (int j = 0; j < q.size(); ++j) {
      std::uniform_real_distribution<double> u(kinematics_->lowerLimits()[j], kinematics_->upperLimits()[j]);
      q[j] = u(rng);
    }
    Eigen::Isometry3d tf_pose;
    ASSERT_TRUE(lookupTcpFor(q, tf_pose)) << "no TF panda_link0 -> panda_hand_tcp for configuration " << k;
    const Eigen::Isometry3d fk = kinematics_->forward(q);
    worst_pos = std::max(worst_pos, (tf_pose.translation() - fk.translation()).norm());
    worst_rot = std::max(worst_rot, Eigen::AngleAxisd(tf_pose.linear().transpose() * fk.linear()).angle());
  }
  EXPECT_LT(worst_pos, 1e-5);
  EXPECT_LT(worst_rot, 1e-5);
}

TEST_F(TfMatchesKinematics, HandEyeStaticTransformEqualsCalibration) {
  std::vector<double> t, r;
  ros::NodeHandle private_nh("~");
  ASSERT_TRUE(private_nh.getParam("hand_eye/translation", t));
  ASSERT_TRUE(private_nh.getParam("hand_eye/rotation", r));
  ASSERT_EQ(t.size(), 3u);
  ASSERT_EQ(r.size(), 4u);
  geometry_msgs::TransformStamped tf;
  ASSERT_NO_THROW(tf = buffer_.lookupTransform("panda_link8", "camera_link", ros::Time(0), ros::Duration(10.0)));
  EXPECT_NEAR(tf.transform.translation.x, t[0], 1e-9);
  EXPECT_NEAR(tf.transform.translation.y, t[1], 1e-9);
  EXPECT_NEAR(tf.transform.translation.z, t[2], 1e-9);
  const Eigen::Quaterniond got(tf.transform.rotation.w, tf.transform.rotation.x, tf.transform.rotation.y,
                               tf.transform.rotation.z);
  const Eigen::Quaterniond want(r[3], r[0], r[1], r[2]);
  EXPECT_LT(got.angularDistance(want.normalized()), 1e-6);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_tf_matches_kinematics");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  ros::shutdown();
  return result;
}
