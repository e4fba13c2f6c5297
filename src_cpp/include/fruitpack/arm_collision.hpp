#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fruitpack/robot_kinematics.hpp"

namespace fruitpack {

// An oriented box of the workcell (table, crate walls, tray), in the base frame.
struct WorldBox {
  std::string name;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // box centre and axes
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();
};

struct Collision {
  int knot = -1;          // plan knot (or -1 for a single configuration)
  double fraction = 0.0;  // where between knot and knot + 1
  std::string link;       // the robot's geometry
  std::string obstacle;   // the workcell box
};

// The arm's collision geometry from the URDF: each link's capsules (a <collision> cylinder;
// its two end spheres are the caps) and boxes (hand body, camera housing, fingers), checked
// against the workcell's boxes. The fingers are placed at a given opening.
class ArmCollisionChecker {
 public:
  // Throws std::invalid_argument when the URDF does not parse or lacks the arm's links.
  explicit ArmCollisionChecker(const std::string& urdf_xml, std::vector<WorldBox> world, double margin = 0.0);
  ~ArmCollisionChecker();
  ArmCollisionChecker(ArmCollisionChecker&&) noexcept;
  ArmCollisionChecker& operator=(ArmCollisionChecker&&) noexcept;

  // Links that are allowed to touch a named box (e.g. the base on the table).
  void allow(const std::string& link, const std::string& obstacle);
  const std::vector<WorldBox>& world() const;
  // The workcell moved (a crate measured where it was put back): the boxes replaced, the
  // allowed contacts (by name) kept.
  void setWorld(std::vector<WorldBox> world);
  int numShapes() const;

  // First collision at configuration q with the fingers opened to `opening` (m). A held
  // fruit is a sphere of `carried_radius` (m, 0: none) about panda_hand_tcp, link "carried".
  std::optional<Collision> check(const JointVector& q, double opening = 0.08, double carried_radius = 0.0) const;
  // First collision along a plan: at every knot and at `substeps` points between knots. A
  // plan whose first knot collides (an arm stopped against the crate) may leave the collision
  // within `escape_knots`; collisions before its first free sample are then not counted. The
  // carried sphere is checked on knots [carried_from, carried_until) (after the lift out of the
  // pile, until the descent into the cell; carried_until < 0: to the end).
  std::optional<Collision> checkPath(const std::vector<JointVector>& knots, int substeps = 4, double opening = 0.08,
                                     int escape_knots = 0, double carried_radius = 0.0, int carried_from = 0,
                                     int carried_until = -1) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Distance from a segment to an oriented box (0 when they touch or intersect).
double segmentBoxDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const WorldBox& box);
// Whether two oriented boxes overlap (separating-axis test), each grown by `margin`.
bool boxesOverlap(const Eigen::Isometry3d& pose_a, const Eigen::Vector3d& half_a, const Eigen::Isometry3d& pose_b,
                  const Eigen::Vector3d& half_b, double margin = 0.0);

}  // namespace fruitpack
