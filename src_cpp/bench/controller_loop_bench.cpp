// controller_loop_bench: the control law's compute time per update, and a standalone
// wall-clock 1 kHz loop (absolute-deadline sleeps, as the controller node's realtime mode)
// over a synthetic plan. Prints one JSON object.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "../tests/panda_limits.hpp"
#include "fruitpack/joint_velocity_controller.hpp"

using namespace fruitpack;
using Clock = std::chrono::steady_clock;

namespace {
ReferencePlan plan(int knots) {
  ReferencePlan p;
  p.states.push_back((ArmVector() << 0, -0.785, 0, -2.356, 0, 1.571, 0.785).finished());
  for (int t = 0; t < knots; ++t) {
    ArmVector u;
    for (int j = 0; j < 7; ++j) u[j] = 0.5 * std::sin(0.05 * t + j);
    p.controls.push_back(u);
    p.states.push_back(p.states.back() + 0.05 * u);
    p.gains.push_back(-10.0 * ArmMatrix::Identity());
  }
  return p;
}

double pct(std::vector<double> v, double p) {
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}
}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::stod(argv[1]) : 10.0;
  // 1. compute time of one update (tight loop)
  JointVelocityController c(fruitpack::testing::pandaLimits());
  const ReferencePlan p = plan(400);
  c.start(p, 0.0);
  ArmVector q = p.states.front();
  std::vector<double> compute;
  for (int k = 0; k < 20000; ++k) {
    const auto t0 = Clock::now();
    const ArmVector v = c.update(k * 0.001, q, 0.001);
    compute.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    q += 0.001 * v;
    if (k % 20000 == 19999) c.start(p, k * 0.001);
  }
  // 2. the wall-clock loop
  JointVelocityController loop(fruitpack::testing::pandaLimits());
  loop.start(p, 0.0);
  q = p.states.front();
  std::vector<double> periods;
  int overruns = 0;
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  auto last = Clock::now();
  const auto end = last + std::chrono::duration<double>(seconds);
  double t = 0.0;
  while (Clock::now() < end) {
    next.tv_nsec += 1000000;
    if (next.tv_nsec >= 1000000000) {
      next.tv_nsec -= 1000000000;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    const auto now = Clock::now();
    const double period = std::chrono::duration<double, std::milli>(now - last).count();
    last = now;
    periods.push_back(period);
    if (period > 2.0) ++overruns;
    t += 0.001;
    q += 0.001 * loop.update(t, q, 0.001);
    if (loop.mode() == ControllerMode::Idle) loop.start(p, t);
  }
  std::printf(
      "{\"compute_p50_ms\": %.6f, \"compute_p99_ms\": %.6f, \"compute_max_ms\": %.6f, "
      "\"period_p50_ms\": %.4f, \"period_p99_ms\": %.4f, \"period_max_ms\": %.4f, \"overruns\": %d, "
      "\"cycles\": %zu}\n",
      pct(compute, 0.5), pct(compute, 0.99), *std::max_element(compute.begin(), compute.end()), pct(periods, 0.5),
      pct(periods, 0.99), *std::max_element(periods.begin(), periods.end()), overruns, periods.size());
  return 0;
}
