#include "fruitpack/point_sampling.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace fruitpack {

namespace {
// Squared distance summed as the torch code does it: (dx^2 + dy^2) + dz^2, in float.
float squaredDistance(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return (dx * dx + dy * dy) + dz * dz;
}
}  // namespace

std::vector<std::int64_t> farthestPointSample(const Eigen::Ref<const PointMatrix>& points, std::size_t m) {
  const auto n = static_cast<std::size_t>(points.rows());
  if (n == 0) throw std::invalid_argument("farthestPointSample: no points");
  if (m > n) throw std::invalid_argument("farthestPointSample: more samples than points");
  std::vector<std::int64_t> out(m);
  std::vector<float> nearest(n, std::numeric_limits<float>::infinity());
  const float* p = points.data();
  std::size_t far = 0;
  for (std::size_t i = 0; i < m; ++i) {
    out[i] = static_cast<std::int64_t>(far);
    const float* c = p + 3 * far;
    std::size_t next = 0;
    float best = -1.0f;
    for (std::size_t j = 0; j < n; ++j) {
      nearest[j] = std::min(nearest[j], squaredDistance(p + 3 * j, c));
      if (nearest[j] > best) {  // strict: the first of equals, as argmax
        best = nearest[j];
        next = j;
      }
    }
    far = next;
  }
  return out;
}

std::vector<std::int64_t> ballQuery(const Eigen::Ref<const PointMatrix>& points,
                                    const Eigen::Ref<const PointMatrix>& centres, double radius, std::size_t k) {
  const auto n = static_cast<std::size_t>(points.rows());
  const auto s = static_cast<std::size_t>(centres.rows());
  if (k == 0 || k > n) throw std::invalid_argument("ballQuery: k must be in 1..points");
  const float r2 = static_cast<float>(radius * radius);
  std::vector<std::int64_t> out(s * k);
  std::vector<std::pair<float, std::size_t>> inside;
  inside.reserve(n);
  for (std::size_t c = 0; c < s; ++c) {
    const float* centre = centres.data() + 3 * c;
    // Only the points inside the ball can be kept; the nearest point fills the rest.
    inside.clear();
    std::pair<float, std::size_t> nearest{std::numeric_limits<float>::infinity(), 0};
    for (std::size_t j = 0; j < n; ++j) {
      const float d = squaredDistance(points.data() + 3 * j, centre);
      if (d < nearest.first) nearest = {d, j};
      if (d <= r2) inside.emplace_back(d, j);
    }
    if (inside.size() > k)  // the k nearest of them (pairs order by distance, then index)
      std::nth_element(inside.begin(), inside.begin() + static_cast<std::ptrdiff_t>(k - 1), inside.end());
    for (std::size_t i = 0; i < k; ++i)
      out[c * k + i] = static_cast<std::int64_t>(i < inside.size() ? inside[i].second : nearest.second);
  }
  return out;
}

NearestThree nearestThree(const Eigen::Ref<const PointMatrix>& fine, const Eigen::Ref<const PointMatrix>& coarse) {
  const auto n = static_cast<std::size_t>(fine.rows());
  const auto s = static_cast<std::size_t>(coarse.rows());
  if (s < 3) throw std::invalid_argument("nearestThree: fewer than 3 coarse points");
  NearestThree out{std::vector<std::int64_t>(n * 3), std::vector<float>(n * 3)};
  for (std::size_t i = 0; i < n; ++i) {
    std::array<float, 3> best{std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                              std::numeric_limits<float>::infinity()};
    std::array<std::int64_t, 3> idx{0, 0, 0};
    for (std::size_t j = 0; j < s; ++j) {
      const float d = squaredDistance(fine.data() + 3 * i, coarse.data() + 3 * j);
      if (d >= best[2]) continue;
      int at = 2;
      while (at > 0 && d < best[static_cast<std::size_t>(at - 1)]) {
        best[static_cast<std::size_t>(at)] = best[static_cast<std::size_t>(at - 1)];
        idx[static_cast<std::size_t>(at)] = idx[static_cast<std::size_t>(at - 1)];
        --at;
      }
      best[static_cast<std::size_t>(at)] = d;
      idx[static_cast<std::size_t>(at)] = static_cast<std::int64_t>(j);
    }
    // Weights on the Euclidean distance, 1e-8 keeping a coincident point finite.
    float total = 0.0f;
    std::array<float, 3> w{};
    for (std::size_t q = 0; q < 3; ++q) {
      w[q] = 1.0f / (std::sqrt(best[q]) + 1e-8f);
      total += w[q];
    }
    for (std::size_t q = 0; q < 3; ++q) {
      out.indices[3 * i + q] = idx[q];
      out.weights[3 * i + q] = w[q] / total;
    }
  }
  return out;
}

}  // namespace fruitpack
