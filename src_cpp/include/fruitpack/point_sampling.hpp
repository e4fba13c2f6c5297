#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace fruitpack {

// PointNet++'s sampling and grouping for the grasp network, outside its graph: the network runs
// in ONNX Runtime on these indices (a loop of argmax steps and a top-k per centre export badly
// and run slowly there). The rules are those of the network's PyTorch code
// (fruitpack.grasping.network), which trains on its own copy of them.

using PointMatrix = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

// m indices spread over the points: the first is point 0, each next the point farthest (squared
// distance, the first of equals) from those taken. Throws std::invalid_argument when m exceeds
// the points or the points are empty.
std::vector<std::int64_t> farthestPointSample(const Eigen::Ref<const PointMatrix>& points, std::size_t m);

// For each centre, the k points nearest to it (a set; its order carries no meaning), those
// farther than radius replaced by the nearest one (short groups repeat it). Row-major
// (centres x k). Throws std::invalid_argument when k exceeds the points.
std::vector<std::int64_t> ballQuery(const Eigen::Ref<const PointMatrix>& points,
                                    const Eigen::Ref<const PointMatrix>& centres, double radius, std::size_t k);

// For each fine point, the 3 nearest coarse points and inverse-distance weights summing to 1
// (feature propagation's interpolation). Row-major (fine x 3). Throws std::invalid_argument
// when there are fewer than 3 coarse points.
struct NearestThree {
  std::vector<std::int64_t> indices;
  std::vector<float> weights;
};
NearestThree nearestThree(const Eigen::Ref<const PointMatrix>& fine, const Eigen::Ref<const PointMatrix>& coarse);

}  // namespace fruitpack
