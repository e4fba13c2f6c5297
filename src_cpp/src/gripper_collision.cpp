#include "fruitpack/gripper_collision.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace fruitpack {

namespace {

HandBox spanBox(double x0, double x1, double y0, double y1, double z0, double z1) {
  HandBox b;
  b.center = Eigen::Vector3d((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2);
  b.size = Eigen::Vector3d(x1 - x0, y1 - y0, z1 - z0);
  return b;
}

struct LocalBox {
  Eigen::Vector3f center, half;
  bool contains(const Eigen::Vector3f& q) const { return ((q - center).cwiseAbs().array() <= half.array()).all(); }
};

}  // namespace

ScoringCloud::ScoringCloud(std::vector<Eigen::Vector3f> points, double cell_size)
    : points_(std::move(points)), inv_(1.0 / cell_size) {
  if (!(cell_size > 0.0)) throw std::invalid_argument("ScoringCloud: cell size must be positive");
  std::vector<std::pair<std::int64_t, std::uint32_t>> keyed;
  keyed.reserve(points_.size());
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const auto& p = points_[i];
    if (!p.allFinite()) continue;
    keyed.emplace_back(key(cellOf(p.x()), cellOf(p.y()), cellOf(p.z())), static_cast<std::uint32_t>(i));
  }
  std::sort(keyed.begin(), keyed.end());
  order_.reserve(keyed.size());
  cells_.reserve(keyed.size() / 4 + 1);
  for (std::size_t i = 0; i < keyed.size(); ++i) {
    if (i == 0 || keyed[i].first != keyed[i - 1].first) cells_[keyed[i].first] = {i, i};
    cells_[keyed[i].first].second = i + 1;
    order_.push_back(keyed[i].second);
  }
}

std::int64_t ScoringCloud::cellOf(double v) const { return static_cast<std::int64_t>(std::floor(v * inv_)); }

std::int64_t ScoringCloud::key(std::int64_t x, std::int64_t y, std::int64_t z) {
  constexpr std::int64_t kOffset = 1 << 20, kMask = (1 << 21) - 1;  // +-10 km at 1 cm cells
  return ((x + kOffset) & kMask) << 42 | ((y + kOffset) & kMask) << 21 | ((z + kOffset) & kMask);
}

GripperBoxes gripperBoxes(const GripperGeometry& g, double opening) {
  opening = std::clamp(opening, 0.0, g.max_opening);
  const double tcp = g.tcpZ();
  GripperBoxes boxes;
  for (const HandBox& hb : {g.hand_box, g.camera_housing}) {
    HandBox b = hb;
    b.center.z() -= tcp;
    boxes.body.push_back(b);
  }
  const double wx = g.finger_width / 2, zt = g.finger_mount_z - tcp, zb = zt + g.finger_length;
  const double y_in = opening / 2, y_out = y_in + g.pad_thickness + g.finger_thickness;
  boxes.fingers.push_back(spanBox(-wx, wx, y_in, y_out, zt, zb));
  boxes.fingers.push_back(spanBox(-wx, wx, -y_out, -y_in, zt, zb));
  boxes.closing = spanBox(-wx, wx, -y_in, y_in, zb - g.pad_length, zb);
  return boxes;
}

GripperCollisionScorer::GripperCollisionScorer(GripperGeometry geometry, double cell_size)
    : geometry_(std::move(geometry)), cell_size_(cell_size) {
  if (!(cell_size_ > 0.0)) throw std::invalid_argument("GripperCollisionScorer: cell size must be positive");
}

std::vector<GraspCollisionCounts> GripperCollisionScorer::score(const std::vector<Eigen::Isometry3d>& grasps,
                                                                const std::vector<double>& openings,
                                                                const std::vector<Eigen::Vector3f>& points,
                                                                const std::vector<std::uint8_t>& target) const {
  return score(grasps, openings, ScoringCloud(points, cell_size_), target);
}

std::vector<GraspCollisionCounts> GripperCollisionScorer::score(const std::vector<Eigen::Isometry3d>& grasps,
                                                                const std::vector<double>& openings,
                                                                const ScoringCloud& grid,
                                                                const std::vector<std::uint8_t>& target) const {
  if (openings.size() != grasps.size())
    throw std::invalid_argument("GripperCollisionScorer: one opening per grasp is needed");
  if (!target.empty() && target.size() != grid.size())
    throw std::invalid_argument("GripperCollisionScorer: the target flags must match the points");
  const std::vector<Eigen::Vector3f>& points = grid.points();
  std::vector<GraspCollisionCounts> counts(grasps.size());
  if (points.empty()) return counts;
  for (std::size_t c = 0; c < grasps.size(); ++c) {
    const Eigen::Isometry3d& T = grasps[c];
    if (!T.matrix().allFinite()) throw std::invalid_argument("GripperCollisionScorer: non-finite grasp pose");
    const GripperBoxes boxes = gripperBoxes(geometry_, openings[c]);
    const Eigen::Matrix3f Rt = T.linear().transpose().cast<float>();
    const Eigen::Vector3f t = T.translation().cast<float>();
    const Eigen::Matrix3d absR = T.linear().cwiseAbs();
    // Points of one category (a union of boxes) are counted once each.
    auto count = [&](const std::vector<HandBox>& group, bool skip_target) {
      std::vector<LocalBox> local;
      for (const auto& b : group) local.push_back({b.center.cast<float>(), (b.size / 2).cast<float>()});
      int n = 0;
      for (std::size_t k = 0; k < group.size(); ++k) {
        const Eigen::Vector3d centre = T * group[k].center, half = absR * (group[k].size / 2);
        grid.forEachIn(centre - half, centre + half, [&](std::uint32_t i) {
          if (skip_target && !target.empty() && target[i]) return;
          const Eigen::Vector3f q = Rt * (points[i] - t);
          if (!local[k].contains(q)) return;
          for (std::size_t j = 0; j < k; ++j)
            if (local[j].contains(q)) return;
          ++n;
        });
      }
      return n;
    };
    counts[c].body = count(boxes.body, false);
    counts[c].finger = count(boxes.fingers, false);
    counts[c].collateral = count({boxes.closing}, true);
  }
  return counts;
}

std::vector<std::uint8_t> gripperHitsWorkcell(const GripperGeometry& g, const std::vector<Eigen::Isometry3d>& grasps,
                                              const std::vector<double>& openings, const std::vector<WorldBox>& world,
                                              double approach, int samples, double margin) {
  if (openings.size() != grasps.size()) throw std::invalid_argument("gripperHitsWorkcell: one opening per grasp");
  samples = std::max(samples, 1);
  std::vector<std::uint8_t> hits(grasps.size(), 0);
  for (std::size_t c = 0; c < grasps.size(); ++c) {
    const GripperBoxes boxes = gripperBoxes(g, openings[c]);
    std::vector<HandBox> all = boxes.body;
    all.insert(all.end(), boxes.fingers.begin(), boxes.fingers.end());
    for (int k = 0; k < samples && !hits[c]; ++k) {
      const double back = samples == 1 ? 0.0 : approach * k / (samples - 1);
      Eigen::Isometry3d T = grasps[c];
      T.translation() -= back * T.linear().col(2);
      for (const auto& b : all) {
        Eigen::Isometry3d pose = T * Eigen::Translation3d(b.center);
        for (const auto& w : world)
          if (boxesOverlap(pose, b.size / 2, w.pose, w.half_size, margin)) {
            hits[c] = 1;
            break;
          }
        if (hits[c]) break;
      }
    }
  }
  return hits;
}

}  // namespace fruitpack
