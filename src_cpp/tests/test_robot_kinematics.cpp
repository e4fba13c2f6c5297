#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <stdexcept>

#include "fruitpack/robot_kinematics.hpp"

namespace {

using fruitpack::JointVector;
using fruitpack::RobotKinematics;

// Franka's published modified DH table (a, d, alpha), an oracle independent of the URDF.
constexpr double kPi = 3.14159265358979323846;
const std::array<std::array<double, 3>, 8> kDh = {{{0.0, 0.333, 0.0},
                                                   {0.0, 0.0, -kPi / 2},
                                                   {0.0, 0.316, kPi / 2},
                                                   {0.0825, 0.0, kPi / 2},
                                                   {-0.0825, 0.384, -kPi / 2},
                                                   {0.0, 0.0, kPi / 2},
                                                   {0.088, 0.0, kPi / 2},
                                                   {0.0, 0.107, 0.0}}};

Eigen::Isometry3d craig(double a, double d, double alpha, double theta) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
  t.translate(Eigen::Vector3d(a, 0, 0));
  t.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
  t.translate(Eigen::Vector3d(0, 0, d));
  return t;
}

Eigen::Isometry3d dhFlange(const JointVector& q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 8; ++i) t = t * craig(kDh[i][0], kDh[i][1], kDh[i][2], i < 7 ? q[i] : 0.0);
  return t;
}

double rotationError(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

JointVector randomConfiguration(const RobotKinematics& kin, std::mt19937& rng) {
  JointVector q(kin.numJoints());
  for (int j = 0; j < kin.numJoints(); ++j) {
    std::uniform_real_distribution<double> u(kin.lowerLimits()[j], kin.upperLimits()[j]);
    q[j] = u(rng);
  }
  return q;
}

class RobotKinematicsTest : public ::testing::Test {
 protected:
  RobotKinematics tcp_ = RobotKinematics::fromFile(FRUITPACK_URDF_PATH);
  RobotKinematics flange_ = RobotKinematics::fromFile(FRUITPACK_URDF_PATH, "panda_link0", "panda_link8");
};

TEST_F(RobotKinematicsTest, ChainHasSevenLimitedJoints) {
  ASSERT_EQ(tcp_.numJoints(), 7);
  EXPECT_EQ(tcp_.jointNames().front(), "panda_joint1");
  EXPECT_EQ(tcp_.jointNames().back(), "panda_joint7");
  EXPECT_NEAR(tcp_.lowerLimits()[3], -3.0718, 1e-12);
  EXPECT_NEAR(tcp_.upperLimits()[5], 3.7525, 1e-12);
  EXPECT_NEAR(tcp_.velocityLimits()[6], 2.61, 1e-12);
}

TEST_F(RobotKinematicsTest, FlangeMatchesFrankaDhAt100RandomConfigurations) {
  std::mt19937 rng(7);
  double worst_pos = 0.0, worst_rot = 0.0;
  for (int k = 0; k < 100; ++k) {
    const JointVector q = randomConfiguration(flange_, rng);
    const Eigen::Isometry3d kdl = flange_.forward(q);
    const Eigen::Isometry3d dh = dhFlange(q);
    worst_pos = std::max(worst_pos, (kdl.translation() - dh.translation()).norm());
    worst_rot = std::max(worst_rot, rotationError(kdl.linear(), dh.linear()));
  }
  EXPECT_LT(worst_pos, 1e-9);
  EXPECT_LT(worst_rot, 1e-9);
}

TEST_F(RobotKinematicsTest, TcpIsAFixedOffsetAlongTheHandAxis) {
  std::mt19937 rng(11);
  for (int k = 0; k < 20; ++k) {
    const JointVector q = randomConfiguration(tcp_, rng);
    const Eigen::Isometry3d rel = flange_.forward(q).inverse() * tcp_.forward(q);
    // panda_hand is turned -45 deg about the flange z; the TCP lies on that axis.
    EXPECT_NEAR(rel.translation().head<2>().norm(), 0.0, 1e-12);
    EXPECT_GT(rel.translation().z(), 0.09);
    EXPECT_LT(rel.translation().z(), 0.13);
    const Eigen::Matrix3d expected = Eigen::AngleAxisd(-kPi / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    EXPECT_LT(rotationError(rel.linear(), expected), 1e-12);
  }
}

TEST_F(RobotKinematicsTest, ReadyPoseLooksDown) {
  JointVector q(7);
  q << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4;
  const Eigen::Isometry3d pose = tcp_.forward(q);
  // The TCP's approach axis points straight down in franka's ready pose.
  EXPECT_NEAR(pose.linear().col(2).z(), -1.0, 1e-9);
  EXPECT_GT(pose.translation().x(), 0.25);
  EXPECT_NEAR(pose.translation().y(), 0.0, 1e-9);
}

TEST_F(RobotKinematicsTest, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(3);
  const double h = 1e-7;
  for (int k = 0; k < 20; ++k) {
    const JointVector q = randomConfiguration(tcp_, rng);
    const fruitpack::Jacobian jac = tcp_.jacobian(q);
    for (int j = 0; j < 7; ++j) {
      JointVector qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      const Eigen::Isometry3d tp = tcp_.forward(qp), tm = tcp_.forward(qm);
      const Eigen::Vector3d dv = (tp.translation() - tm.translation()) / (2 * h);
      // Angular velocity from the rotation change: log(R_m^T R_p) / 2h, in the base frame.
      const Eigen::AngleAxisd aa(tm.linear().transpose() * tp.linear());
      const Eigen::Vector3d dw = tm.linear() * (aa.axis() * aa.angle()) / (2 * h);
      EXPECT_LT((jac.col(j).head<3>() - dv).norm(), 1e-6) << "joint " << j;
      EXPECT_LT((jac.col(j).tail<3>() - dw).norm(), 1e-6) << "joint " << j;
    }
  }
}

TEST_F(RobotKinematicsTest, RejectsBadInput) {
  EXPECT_THROW(tcp_.forward(JointVector::Zero(6)), std::invalid_argument);
  EXPECT_THROW(RobotKinematics("<robot name='x'>", "a", "b"), std::invalid_argument);
  EXPECT_THROW(RobotKinematics::fromFile(FRUITPACK_URDF_PATH, "panda_link0", "no_such_link"), std::invalid_argument);
  EXPECT_THROW(RobotKinematics::fromFile("/nonexistent.urdf"), std::invalid_argument);
  JointVector q = JointVector::Zero(7);
  EXPECT_FALSE(tcp_.withinLimits(q));  // joint 4 upper limit is -0.0698
  q[3] = -1.0;
  EXPECT_TRUE(tcp_.withinLimits(q));
  EXPECT_FALSE(tcp_.withinLimits(q, 1.0));
}

}  // namespace
