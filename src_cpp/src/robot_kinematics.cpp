#include "fruitpack/robot_kinematics.hpp"

#include "kdl_eigen.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace fruitpack {

struct RobotKinematics::Impl {
  std::string base;
  std::string tip;
  KDL::Chain chain;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk;
  std::unique_ptr<KDL::ChainJntToJacSolver> jac;
  std::vector<std::string> joint_names;
  JointVector lower, upper, velocity;
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();

  KDL::JntArray toKdl(const JointVector& q) const {
    if (q.size() != static_cast<Eigen::Index>(chain.getNrOfJoints())) {
      throw std::invalid_argument("expected " + std::to_string(chain.getNrOfJoints()) + " joint values, got " +
                                  std::to_string(q.size()));
    }
    KDL::JntArray out(chain.getNrOfJoints());
    out.data = q;
    return out;
  }
};

RobotKinematics::RobotKinematics(const std::string& urdf_xml, const std::string& base_link, const std::string& tip_link)
    : impl_(std::make_unique<Impl>()) {
  impl_->base = base_link;
  impl_->tip = tip_link;
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model) throw std::invalid_argument("the robot description does not parse as URDF");
  KDL::Tree tree;
  if (!kdl_parser::treeFromUrdfModel(*model, tree)) {
    throw std::invalid_argument("kdl_parser could not build a KDL tree from the URDF");
  }
  if (!tree.getChain(base_link, tip_link, impl_->chain)) {
    throw std::invalid_argument("no kinematic chain from '" + base_link + "' to '" + tip_link + "' in the URDF");
  }
  const auto n = static_cast<Eigen::Index>(impl_->chain.getNrOfJoints());
  impl_->lower.resize(n);
  impl_->upper.resize(n);
  impl_->velocity.resize(n);
  Eigen::Index i = 0;
  for (const auto& segment : impl_->chain.segments) {
    const KDL::Joint& joint = segment.getJoint();
    if (joint.getType() == KDL::Joint::None) continue;
    const auto urdf_joint = model->getJoint(joint.getName());
    impl_->joint_names.push_back(joint.getName());
    if (!urdf_joint || !urdf_joint->limits) {
      throw std::invalid_argument("joint '" + joint.getName() + "' has no limits in the URDF");
    }
    impl_->lower[i] = urdf_joint->limits->lower;
    impl_->upper[i] = urdf_joint->limits->upper;
    impl_->velocity[i] = urdf_joint->limits->velocity;
    ++i;
  }
  impl_->fk = std::make_unique<KDL::ChainFkSolverPos_recursive>(impl_->chain);
  impl_->jac = std::make_unique<KDL::ChainJntToJacSolver>(impl_->chain);
}

RobotKinematics RobotKinematics::fromFile(const std::string& urdf_path, const std::string& base_link,
                                          const std::string& tip_link) {
  std::ifstream file(urdf_path);
  if (!file) throw std::invalid_argument("cannot read URDF file '" + urdf_path + "'");
  std::stringstream text;
  text << file.rdbuf();
  return RobotKinematics(text.str(), base_link, tip_link);
}

RobotKinematics::~RobotKinematics() = default;
RobotKinematics::RobotKinematics(RobotKinematics&&) noexcept = default;
RobotKinematics& RobotKinematics::operator=(RobotKinematics&&) noexcept = default;

int RobotKinematics::numJoints() const { return static_cast<int>(impl_->chain.getNrOfJoints()); }
const std::vector<std::string>& RobotKinematics::jointNames() const { return impl_->joint_names; }
const JointVector& RobotKinematics::lowerLimits() const { return impl_->lower; }
const JointVector& RobotKinematics::upperLimits() const { return impl_->upper; }
const JointVector& RobotKinematics::velocityLimits() const { return impl_->velocity; }
const std::string& RobotKinematics::baseLink() const { return impl_->base; }
const std::string& RobotKinematics::tipLink() const { return impl_->tip; }

void RobotKinematics::setTool(const Eigen::Isometry3d& tool) { impl_->tool = tool; }
const Eigen::Isometry3d& RobotKinematics::tool() const { return impl_->tool; }

namespace {
using detail::toEigen;
}  // namespace

Eigen::Isometry3d RobotKinematics::forward(const JointVector& q) const {
  KDL::Frame frame;
  if (impl_->fk->JntToCart(impl_->toKdl(q), frame) < 0) throw std::runtime_error("KDL forward kinematics failed");
  return toEigen(frame) * impl_->tool;
}

void RobotKinematics::forwardWithJacobian(const JointVector& q, Eigen::Isometry3d& pose, Jacobian& jac) const {
  const KDL::JntArray qk = impl_->toKdl(q);
  KDL::Frame frame;
  if (impl_->fk->JntToCart(qk, frame) < 0) throw std::runtime_error("KDL forward kinematics failed");
  KDL::Jacobian kj(impl_->chain.getNrOfJoints());
  if (impl_->jac->JntToJac(qk, kj) < 0) throw std::runtime_error("KDL Jacobian failed");
  pose = toEigen(frame);
  jac = kj.data;
  detail::applyTool(impl_->tool, pose, jac);
}

Jacobian RobotKinematics::jacobian(const JointVector& q) const {
  Eigen::Isometry3d pose;
  Jacobian jac;
  forwardWithJacobian(q, pose, jac);
  return jac;
}

bool RobotKinematics::withinLimits(const JointVector& q, double margin) const {
  if (q.size() != impl_->lower.size()) return false;
  return ((q.array() >= impl_->lower.array() + margin) && (q.array() <= impl_->upper.array() - margin)).all();
}

}  // namespace fruitpack
