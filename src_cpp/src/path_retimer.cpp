#include "fruitpack/path_retimer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace fruitpack {

// ------------------------------------------------------------------ spline

NaturalSpline::NaturalSpline(const Eigen::MatrixXd& values)
    : y_(values), m_(Eigen::MatrixXd::Zero(values.rows(), values.cols())) {
  const Eigen::Index n = y_.rows();
  if (n < 2) return;
  // Second derivatives: m[i-1] + 4 m[i] + m[i+1] = 6 (y[i+1] - 2 y[i] + y[i-1]), m[0] = m[n-1] = 0
  // (the Thomas algorithm on the tridiagonal system, every dimension at once).
  std::vector<double> c(static_cast<std::size_t>(n), 0.0);
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, y_.cols());
  for (Eigen::Index i = 1; i + 1 < n; ++i) {
    // c[0] and d.row(0) are zero: the first equation has no sub-diagonal term
    const double denom = 4.0 - c[static_cast<std::size_t>(i - 1)];
    c[static_cast<std::size_t>(i)] = 1.0 / denom;
    const Eigen::RowVectorXd rhs = 6.0 * (y_.row(i + 1) - 2.0 * y_.row(i) + y_.row(i - 1));
    d.row(i) = (rhs - d.row(i - 1)) / denom;
  }
  for (Eigen::Index i = n - 2; i >= 1; --i) m_.row(i) = d.row(i) - c[static_cast<std::size_t>(i)] * m_.row(i + 1);
}

int NaturalSpline::segment(double s, double& t) const {
  const int last = static_cast<int>(y_.rows()) - 2;
  const int i = std::clamp(static_cast<int>(std::floor(s)), 0, std::max(last, 0));
  t = s - i;
  return i;
}

Eigen::VectorXd NaturalSpline::value(double s) const {
  if (y_.rows() < 2) return y_.row(0).transpose();
  double t;
  const int i = segment(s, t);
  const double a = 1.0 - t;
  return (a * y_.row(i) + t * y_.row(i + 1) + ((a * a * a - a) * m_.row(i) + (t * t * t - t) * m_.row(i + 1)) / 6.0)
      .transpose();
}

Eigen::VectorXd NaturalSpline::first(double s) const {
  if (y_.rows() < 2) return Eigen::VectorXd::Zero(y_.cols());
  double t;
  const int i = segment(s, t);
  const double a = 1.0 - t;
  return (y_.row(i + 1) - y_.row(i) + ((1.0 - 3.0 * a * a) * m_.row(i) + (3.0 * t * t - 1.0) * m_.row(i + 1)) / 6.0)
      .transpose();
}

Eigen::VectorXd NaturalSpline::second(double s) const {
  if (y_.rows() < 2) return Eigen::VectorXd::Zero(y_.cols());
  double t;
  const int i = segment(s, t);
  return ((1.0 - t) * m_.row(i) + t * m_.row(i + 1)).transpose();
}

// ------------------------------------------------------------------ the reachability analysis

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Half-planes a u + b x <= c in the (u, x) plane of one waypoint.
struct HalfPlane {
  double a, b, c;
};

struct Stage {
  std::vector<HalfPlane> planes;  // acceleration constraints
  double x_max = kInf;            // velocity constraints: x <= x_max
};

// Extremes of x over {a u + b x <= c} with 0 <= x <= x_max and lo <= x + 2 delta u <= hi, by
// the polygon's vertices (a handful of constraints: enumerating them is exact and cheap).
// Returns false when the set is empty.
bool xRange(const Stage& st, double delta, double lo, double hi, double& x_lo, double& x_hi) {
  std::vector<HalfPlane> p = st.planes;
  const double x_cap = std::min(st.x_max, 1e9);
  p.push_back({0.0, -1.0, 0.0});           // x >= 0
  p.push_back({0.0, 1.0, x_cap});          // x <= x_max
  p.push_back({2.0 * delta, 1.0, hi});     // x + 2 delta u <= hi
  p.push_back({-2.0 * delta, -1.0, -lo});  // x + 2 delta u >= lo
  const double tol = 1e-9 * (1.0 + x_cap);
  x_lo = kInf;
  x_hi = -kInf;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double det = p[i].a * p[j].b - p[j].a * p[i].b;
      if (std::abs(det) < 1e-14) continue;
      const double u = (p[i].c * p[j].b - p[j].c * p[i].b) / det;
      const double x = (p[i].a * p[j].c - p[j].a * p[i].c) / det;
      bool inside = true;
      for (const auto& h : p)
        if (h.a * u + h.b * x > h.c + tol * (1.0 + std::abs(h.a) + std::abs(h.b))) {
          inside = false;
          break;
        }
      if (!inside) continue;
      x_lo = std::min(x_lo, x);
      x_hi = std::max(x_hi, x);
    }
  if (!(x_lo <= x_hi)) return false;
  x_lo = std::max(x_lo, 0.0);
  return true;
}

// The admissible u at a known x: [u_lo, u_hi] from the acceleration constraints.
void uRange(const Stage& st, double x, double& u_lo, double& u_hi) {
  u_lo = -kInf;
  u_hi = kInf;
  for (const auto& h : st.planes) {
    const double rest = h.c - h.b * x;
    if (h.a > 1e-14)
      u_hi = std::min(u_hi, rest / h.a);
    else if (h.a < -1e-14)
      u_lo = std::max(u_lo, rest / h.a);
  }
}

// Adds |g u + h x| <= limit for one coordinate.
void addBound(Stage& st, double g, double h, double limit) {
  if (!std::isfinite(limit)) return;
  st.planes.push_back({g, h, limit});
  st.planes.push_back({-g, -h, limit});
}

}  // namespace

RetimedTrajectory retimePath(const RetimePath& path, const RetimeLimits& limits, double dt) {
  RetimedTrajectory out;
  const std::size_t n = path.waypoints.size();
  if (n < 2) {
    out.reason = "a path needs at least two waypoints";
    return out;
  }
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    out.reason = "dt must be positive";
    return out;
  }
  if (!(limits.velocity_max.array() > 0.0).all() || !(limits.acceleration_max.array() > 0.0).all() ||
      !(limits.jerk_max.array() > 0.0).all() || !limits.velocity_max.allFinite() ||
      !limits.acceleration_max.allFinite() || !limits.jerk_max.allFinite()) {
    out.reason = "retiming needs positive, finite joint velocity, acceleration and jerk limits";
    return out;
  }
  if ((!path.tcp.empty() && path.tcp.size() != n) || (!path.tcp_speed_max.empty() && path.tcp_speed_max.size() != n)) {
    out.reason = "the TCP points and speed caps must be one per waypoint";
    return out;
  }
  for (const auto& q : path.waypoints)
    if (!q.allFinite()) {
      out.reason = "the path has non-finite waypoints";
      return out;
    }
  const bool with_tcp = !path.tcp.empty();
  Eigen::MatrixXd joints(static_cast<Eigen::Index>(n), kArmDof), tcp(static_cast<Eigen::Index>(n), 3);
  for (std::size_t i = 0; i < n; ++i) {
    joints.row(static_cast<Eigen::Index>(i)) = path.waypoints[i].transpose();
    if (with_tcp) tcp.row(static_cast<Eigen::Index>(i)) = path.tcp[i].transpose();
  }
  const NaturalSpline q(joints), p(with_tcp ? tcp : Eigen::MatrixXd::Zero(2, 3));
  const double delta = 1.0;  // s between waypoints

  // The limits hold at the waypoints; between them, and in the knots' finite differences, a
  // little more can show. The knots are what the controller gets: where they exceed a limit,
  // the limits are scaled down by what they exceeded it by, and the path is retimed again.
  double accel_scale = 1.0, velocity_scale = 1.0;
  for (int attempt = 0; attempt < 8; ++attempt) {
    // Constraints per segment, at both of its ends (TOPP-RA's interpolation scheme): u is the
    // segment's, x at its start and x + 2 delta u at its end, so that the acceleration holds over
    // the whole segment and not only where it starts (the collocation scheme let bang-bang
    // profiles reach 1.7 times the limit at the segment's end on a curved path).
    std::vector<Stage> stages(n);
    for (std::size_t i = 0; i < n; ++i) {
      Stage& st = stages[i];
      for (std::size_t end = i; end <= std::min(i + 1, n - 1); ++end) {
        const double s = static_cast<double>(end);
        const double reach = end == i ? 0.0 : 2.0 * delta;  // x at this end = x + reach u
        const Eigen::VectorXd d1 = q.first(s), d2 = q.second(s);
        for (int j = 0; j < kArmDof; ++j)
          addBound(st, d1(j) + reach * d2(j), d2(j), accel_scale * limits.acceleration_max(j));
        if (with_tcp) {
          const Eigen::VectorXd c1 = p.first(s), c2 = p.second(s);
          // the sphere's inscribed box: each axis within a / sqrt(3), so the vector within a
          const double a = accel_scale * limits.tcp_acceleration_max / std::sqrt(3.0);
          for (int k = 0; k < 3; ++k) addBound(st, c1(k) + reach * c2(k), c2(k), a);
        }
      }
      const double s = static_cast<double>(i);
      const Eigen::VectorXd d1 = q.first(s);
      for (int j = 0; j < kArmDof; ++j)
        if (std::abs(d1(j)) > 1e-12)
          st.x_max = std::min(st.x_max, std::pow(velocity_scale * limits.velocity_max(j) / d1(j), 2));
      if (with_tcp) {
        const Eigen::VectorXd c1 = p.first(s);
        const double cap = path.tcp_speed_max.empty() ? kInf : path.tcp_speed_max[i];
        if (std::isfinite(cap) && c1.norm() > 1e-12) st.x_max = std::min(st.x_max, std::pow(cap / c1.norm(), 2));
      }
    }
    // Backward: the controllable sets, from rest at the end.
    std::vector<double> k_lo(n, 0.0), k_hi(n, 0.0);
    bool feasible = true;
    for (std::size_t i = n - 1; i-- > 0;) {
      double lo, hi;
      if (!xRange(stages[i], delta, k_lo[i + 1], k_hi[i + 1], lo, hi)) {
        feasible = false;
        std::ostringstream s;
        s << "no admissible path speed at waypoint " << i;
        out.reason = s.str();
        break;
      }
      k_lo[i] = lo;
      k_hi[i] = hi;
    }
    if (!feasible) return out;
    // Forward: the greatest admissible u from rest at the start.
    std::vector<double> x(n, 0.0), u(n - 1, 0.0);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      double u_lo, u_hi;
      uRange(stages[i], x[i], u_lo, u_hi);
      u_hi = std::min(u_hi, (k_hi[i + 1] - x[i]) / (2.0 * delta));
      u_lo = std::max(u_lo, (k_lo[i + 1] - x[i]) / (2.0 * delta));
      u[i] = u_hi >= u_lo ? u_hi : u_lo;  // rounding can cross them by a hair: stay controllable
      x[i + 1] = std::clamp(x[i] + 2.0 * delta * u[i], k_lo[i + 1], k_hi[i + 1]);
      u[i] = (x[i + 1] - x[i]) / (2.0 * delta);
    }
    // Time at each waypoint: a segment's mean path speed is the mean of its ends' (u constant).
    std::vector<double> t(n, 0.0);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double v0 = std::sqrt(std::max(x[i], 0.0)), v1 = std::sqrt(std::max(x[i + 1], 0.0));
      if (v0 + v1 <= 1e-12) {
        out.reason = "the path speed fell to zero inside the path";
        return out;
      }
      t[i + 1] = t[i] + 2.0 * delta / (v0 + v1);
    }
    const double total = t.back();
    const auto knots = static_cast<std::size_t>(std::max(1.0, std::ceil(total / dt - 1e-9)));
    out.dt = total / static_cast<double>(knots);
    out.duration = total;
    // The path parameter at each knot's time.
    std::vector<double> s_at(knots + 1, 0.0);
    std::size_t seg = 0;
    for (std::size_t k = 0; k <= knots; ++k) {
      const double tk = std::min(static_cast<double>(k) * out.dt, total);
      while (seg + 2 < n && t[seg + 1] < tk) ++seg;
      const double tau = tk - t[seg];
      const double v0 = std::sqrt(std::max(x[seg], 0.0));
      s_at[k] = std::clamp(static_cast<double>(seg) + v0 * tau + 0.5 * u[seg] * tau * tau, static_cast<double>(seg),
                           static_cast<double>(seg + 1));
    }
    s_at.back() = static_cast<double>(n - 1);
    out.states.assign(knots + 1, ArmVector::Zero());
    for (std::size_t k = 0; k <= knots; ++k) out.states[k] = q.value(s_at[k]);
    out.states.front() = path.waypoints.front();
    out.states.back() = path.waypoints.back();
    out.controls.assign(knots, ArmVector::Zero());
    out.path_index.assign(knots, 0.0);
    for (std::size_t k = 0; k < knots; ++k) {
      out.controls[k] = (out.states[k + 1] - out.states[k]) / out.dt;
      out.path_index[k] = s_at[k];
    }
    // Peaks, as shares of the (unscaled) limits; the controls' differences are the knots'
    // accelerations, and theirs the jerk, each from rest before the first and after the last.
    out.peak_velocity = out.peak_acceleration = out.peak_jerk = out.peak_tcp_acceleration = 0.0;
    ArmVector prev_v = ArmVector::Zero(), prev_a = ArmVector::Zero();
    for (std::size_t k = 0; k <= knots; ++k) {
      const ArmVector v = k < knots ? out.controls[k] : ArmVector::Zero();
      const ArmVector a = (v - prev_v) / out.dt;
      const ArmVector jerk = (a - prev_a) / out.dt;
      out.peak_velocity = std::max(out.peak_velocity, v.cwiseAbs().cwiseQuotient(limits.velocity_max).maxCoeff());
      out.peak_acceleration =
          std::max(out.peak_acceleration, a.cwiseAbs().cwiseQuotient(limits.acceleration_max).maxCoeff());
      out.peak_jerk = std::max(out.peak_jerk, jerk.cwiseAbs().cwiseQuotient(limits.jerk_max).maxCoeff());
      prev_v = v;
      prev_a = a;
    }
    if (with_tcp && std::isfinite(limits.tcp_acceleration_max) && knots >= 2) {
      for (std::size_t k = 1; k < knots; ++k) {
        const Eigen::Vector3d acc =
            (p.value(s_at[k + 1]) - 2.0 * p.value(s_at[k]) + p.value(s_at[k - 1])) / (out.dt * out.dt);
        out.peak_tcp_acceleration = std::max(out.peak_tcp_acceleration, acc.norm() / limits.tcp_acceleration_max);
      }
    }
    constexpr double kSlack = 1e-9;
    if (out.peak_jerk <= 1.0 + kSlack && out.peak_acceleration <= 1.0 + kSlack && out.peak_velocity <= 1.0 + kSlack &&
        out.peak_tcp_acceleration <= 1.0 + kSlack) {
      out.ok = true;
      out.reason.clear();
      return out;
    }
    std::ostringstream s;
    s << "the retimed knots reach " << out.peak_velocity << " of the velocity, " << out.peak_acceleration
      << " of the acceleration, " << out.peak_jerk << " of the jerk and " << out.peak_tcp_acceleration
      << " of the TCP acceleration limit";
    out.reason = s.str();
    const double over_a = std::max(out.peak_acceleration, out.peak_tcp_acceleration);
    if (over_a > 1.0) accel_scale *= 0.98 / over_a;
    if (out.peak_jerk > 1.0) accel_scale *= 0.8;
    if (out.peak_velocity > 1.0) velocity_scale *= 0.99 / out.peak_velocity;
  }
  return out;
}

}  // namespace fruitpack
