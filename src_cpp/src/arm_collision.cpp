#include "fruitpack/arm_collision.hpp"

#include "kdl_eigen.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

namespace fruitpack {

namespace {

Eigen::Isometry3d toEigen(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() << p.position.x, p.position.y, p.position.z;
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  return t;
}

using detail::toEigen;

double pointBoxDistance(const Eigen::Vector3d& p_local, const Eigen::Vector3d& half) {
  return (p_local.cwiseAbs() - half).cwiseMax(0.0).norm();
}

struct LinkCapsule {
  Eigen::Vector3d p0, p1;  // link frame
  double radius;
  std::string name;
  double bound() const { return 0.5 * (p1 - p0).norm() + radius; }  // bounding sphere about the midpoint
};

struct LinkBox {
  Eigen::Isometry3d pose;  // in the link frame
  Eigen::Vector3d half;
  std::string name;
  double bound() const { return half.norm(); }
};

// Cheap rejection: a sphere that cannot reach the box.
bool sphereMissesBox(const Eigen::Vector3d& centre, double radius, const WorldBox& box) {
  const Eigen::Vector3d local = box.pose.inverse(Eigen::Isometry) * centre;
  return pointBoxDistance(local, box.half_size) > radius;
}

// One moving frame of the robot with its shapes: a segment of the arm chain, or a finger
// (hand frame * mount * slide by +-opening/2).
struct Body {
  std::string link;
  int segment = -1;     // index into the chain's segments (frame after that segment)
  int finger_side = 0;  // +1 left, -1 right, 0 not a finger
  Eigen::Isometry3d finger_origin = Eigen::Isometry3d::Identity();  // finger joint origin in the hand
  std::vector<LinkCapsule> capsules;
  std::vector<LinkBox> boxes;
};

}  // namespace

double segmentBoxDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const WorldBox& box) {
  const Eigen::Isometry3d inv = box.pose.inverse(Eigen::Isometry);
  const Eigen::Vector3d la = inv * a, lb = inv * b;
  // The distance along the segment is convex: golden-section search.
  double lo = 0.0, hi = 1.0;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  auto f = [&](double t) { return pointBoxDistance(la + t * (lb - la), box.half_size); };
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  for (int i = 0; i < 40 && hi - lo > 1e-6; ++i) {
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = f(x2);
    }
  }
  return std::min({f(0.0), f(1.0), f1, f2});
}

bool boxesOverlap(const Eigen::Isometry3d& pa, const Eigen::Vector3d& ha, const Eigen::Isometry3d& pb,
                  const Eigen::Vector3d& hb, double margin) {
  const Eigen::Matrix3d A = pa.linear(), B = pb.linear();
  const Eigen::Vector3d d = pb.translation() - pa.translation();
  const Eigen::Vector3d ea = ha.array() + margin, eb = hb.array() + margin;
  std::vector<Eigen::Vector3d> axes;
  for (int i = 0; i < 3; ++i) axes.push_back(A.col(i));
  for (int i = 0; i < 3; ++i) axes.push_back(B.col(i));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d c = A.col(i).cross(B.col(j));
      if (c.squaredNorm() > 1e-12) axes.push_back(c.normalized());
    }
  for (const auto& axis : axes) {
    double ra = 0.0, rb = 0.0;
    for (int i = 0; i < 3; ++i) {
      ra += ea[i] * std::abs(A.col(i).dot(axis));
      rb += eb[i] * std::abs(B.col(i).dot(axis));
    }
    if (std::abs(d.dot(axis)) > ra + rb) return false;
  }
  return true;
}

struct ArmCollisionChecker::Impl {
  KDL::Chain chain;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk;
  int hand_segment = -1;
  Eigen::Isometry3d hand_to_tcp = Eigen::Isometry3d::Identity();
  std::vector<Body> bodies;
  std::vector<WorldBox> world;
  double margin = 0.0;
  std::set<std::pair<std::string, std::string>> allowed;

  bool isAllowed(const std::string& link, const std::string& obstacle) const {
    return allowed.count({link, obstacle}) > 0 || allowed.count({link, "*"}) > 0;
  }

  std::optional<Collision> checkConfiguration(const JointVector& q, double opening, double carried_radius) const {
    KDL::JntArray qk(chain.getNrOfJoints());
    qk.data = q;
    std::vector<Eigen::Isometry3d> frames(chain.getNrOfSegments());
    for (unsigned s = 0; s < chain.getNrOfSegments(); ++s) {
      KDL::Frame f;
      fk->JntToCart(qk, f, static_cast<int>(s) + 1);
      frames[s] = toEigen(f);
    }
    for (const Body& body : bodies) {
      Eigen::Isometry3d T;
      if (body.finger_side != 0) {
        T = frames[static_cast<std::size_t>(hand_segment)] * body.finger_origin *
            Eigen::Translation3d(0.0, body.finger_side * opening / 2.0, 0.0);
      } else {
        T = frames[static_cast<std::size_t>(body.segment)];
      }
      for (const WorldBox& box : world) {
        if (isAllowed(body.link, box.name)) continue;
        for (const LinkCapsule& c : body.capsules) {
          const Eigen::Vector3d a = T * c.p0, b = T * c.p1;
          if (sphereMissesBox(0.5 * (a + b), c.bound() + margin, box)) continue;
          if (segmentBoxDistance(a, b, box) < c.radius + margin) {
            return Collision{-1, 0.0, body.link + "/" + c.name, box.name};
          }
        }
        for (const LinkBox& b : body.boxes) {
          const Eigen::Isometry3d pose = T * b.pose;
          if (sphereMissesBox(pose.translation(), b.bound() + margin, box)) continue;
          if (boxesOverlap(pose, b.half, box.pose, box.half_size, margin)) {
            return Collision{-1, 0.0, body.link + "/" + b.name, box.name};
          }
        }
      }
    }
    if (carried_radius > 0.0) {
      const Eigen::Vector3d centre = (frames[static_cast<std::size_t>(hand_segment)] * hand_to_tcp).translation();
      for (const WorldBox& box : world) {
        if (isAllowed("carried", box.name)) continue;
        if (pointBoxDistance(box.pose.inverse(Eigen::Isometry) * centre, box.half_size) < carried_radius + margin) {
          return Collision{-1, 0.0, "carried", box.name};
        }
      }
    }
    return std::nullopt;
  }
};

ArmCollisionChecker::ArmCollisionChecker(const std::string& urdf_xml, std::vector<WorldBox> world, double margin)
    : impl_(std::make_unique<Impl>()) {
  impl_->world = std::move(world);
  impl_->margin = margin;
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model) throw std::invalid_argument("the robot description does not parse as URDF");
  KDL::Tree tree;
  if (!kdl_parser::treeFromUrdfModel(*model, tree) || !tree.getChain("panda_link0", "panda_hand", impl_->chain)) {
    throw std::invalid_argument("no chain panda_link0 -> panda_hand in the URDF");
  }
  impl_->fk = std::make_unique<KDL::ChainFkSolverPos_recursive>(impl_->chain);
  auto shapesOf = [&](const std::string& link_name, Body& body) {
    const auto link = model->getLink(link_name);
    if (!link) throw std::invalid_argument("URDF has no link '" + link_name + "'");
    for (const auto& col : link->collision_array) {
      const Eigen::Isometry3d origin = toEigen(col->origin);
      if (col->geometry->type == urdf::Geometry::CYLINDER) {
        const auto* cyl = static_cast<const urdf::Cylinder*>(col->geometry.get());
        const Eigen::Vector3d half(0.0, 0.0, cyl->length / 2.0);
        body.capsules.push_back({origin * (-half), origin * half, cyl->radius, col->name});
      } else if (col->geometry->type == urdf::Geometry::BOX) {
        const auto* box = static_cast<const urdf::Box*>(col->geometry.get());
        body.boxes.push_back({origin, Eigen::Vector3d(box->dim.x, box->dim.y, box->dim.z) / 2.0, col->name});
      }  // spheres: the caps of the capsules above
    }
  };
  // Segment s of the chain ends at the frame of its child link.
  for (unsigned s = 0; s < impl_->chain.getNrOfSegments(); ++s) {
    Body body;
    body.link = impl_->chain.getSegment(s).getName();
    body.segment = static_cast<int>(s);
    shapesOf(body.link, body);
    if (body.link == "panda_hand") impl_->hand_segment = static_cast<int>(s);
    if (!body.capsules.empty() || !body.boxes.empty()) impl_->bodies.push_back(body);
  }
  // panda_link0, the base fixed on the table, is not checked. The fingers hang off the hand.
  for (const auto& [finger, side] : {std::pair<std::string, int>{"panda_leftfinger", 1}, {"panda_rightfinger", -1}}) {
    Body body;
    body.link = finger;
    body.finger_side = side;
    const auto link = model->getLink(finger);
    if (!link || !link->parent_joint) throw std::invalid_argument("URDF has no finger '" + finger + "' with a joint");
    const auto joint = link->parent_joint;
    body.finger_origin = toEigen(joint->parent_to_joint_origin_transform);
    shapesOf(finger, body);
    impl_->bodies.push_back(body);
  }
  if (impl_->hand_segment < 0) throw std::invalid_argument("panda_hand is not on the arm chain");
  const auto tcp = model->getLink("panda_hand_tcp");
  if (!tcp || !tcp->parent_joint || tcp->parent_joint->parent_link_name != "panda_hand") {
    throw std::invalid_argument("URDF has no panda_hand_tcp fixed to panda_hand");
  }
  impl_->hand_to_tcp = toEigen(tcp->parent_joint->parent_to_joint_origin_transform);
}

ArmCollisionChecker::~ArmCollisionChecker() = default;
ArmCollisionChecker::ArmCollisionChecker(ArmCollisionChecker&&) noexcept = default;
ArmCollisionChecker& ArmCollisionChecker::operator=(ArmCollisionChecker&&) noexcept = default;

void ArmCollisionChecker::allow(const std::string& link, const std::string& obstacle) {
  impl_->allowed.insert({link, obstacle});
}
const std::vector<WorldBox>& ArmCollisionChecker::world() const { return impl_->world; }
void ArmCollisionChecker::setWorld(std::vector<WorldBox> world) { impl_->world = std::move(world); }
int ArmCollisionChecker::numShapes() const {
  int n = 0;
  for (const auto& b : impl_->bodies) n += static_cast<int>(b.capsules.size() + b.boxes.size());
  return n;
}

std::optional<Collision> ArmCollisionChecker::check(const JointVector& q, double opening, double carried_radius) const {
  if (q.size() != static_cast<Eigen::Index>(impl_->chain.getNrOfJoints()) || !q.allFinite()) {
    throw std::invalid_argument("configuration must hold 7 finite values");
  }
  return impl_->checkConfiguration(q, opening, carried_radius);
}

std::optional<Collision> ArmCollisionChecker::checkPath(const std::vector<JointVector>& knots, int substeps,
                                                        double opening, int escape_knots, double carried_radius,
                                                        int carried_from, int carried_until) const {
  // A plan that starts in collision, or touches within its first segment (an arm stopped
  // against a crate wall), may leave it within escape_knots: that first run of collisions is
  // tolerated; once a sample is free after it (or past escape_knots) every collision counts.
  bool escaping = escape_knots > 0;
  bool in_run = false;
  for (std::size_t k = 0; k < knots.size(); ++k) {
    const int n = (k + 1 < knots.size()) ? std::max(substeps, 1) : 1;
    for (int s = 0; s < n; ++s) {
      const double f = static_cast<double>(s) / n;
      const JointVector q = (k + 1 < knots.size()) ? JointVector((1.0 - f) * knots[k] + f * knots[k + 1]) : knots[k];
      const int knot = static_cast<int>(k);
      const bool carrying = knot >= carried_from && (carried_until < 0 || knot < carried_until);
      if (auto c = check(q, opening, carrying ? carried_radius : 0.0)) {
        if (escaping && (k == 0 || in_run) && static_cast<int>(k) < escape_knots) {
          in_run = true;
          continue;
        }
        c->knot = static_cast<int>(k);
        c->fraction = f;
        return c;
      }
      if (in_run || k > 0) escaping = false;
      in_run = false;
    }
  }
  return std::nullopt;
}

}  // namespace fruitpack
