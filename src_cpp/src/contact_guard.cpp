#include "fruitpack/contact_guard.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace fruitpack {

ContactGuard::ContactGuard(double max_age) : max_age_(max_age) {
  if (!(max_age > 0.0) || !std::isfinite(max_age))
    throw std::invalid_argument("ContactGuard: max_age must be positive");
}

std::string ContactGuard::arm(double force_limit) {
  if (!std::isfinite(force_limit) || force_limit < 0.0) {
    return "contact force limit must be a finite value >= 0 (0: no guard)";
  }
  limit_ = force_limit;
  tripped_ = false;
  trip_force_ = 0.0;
  return "";
}

void ContactGuard::disarm() {
  limit_ = 0.0;
  tripped_ = false;
  trip_force_ = 0.0;
}

void ContactGuard::observe(const Wrench& wrench, double t) {
  if (!wrench.allFinite() || !std::isfinite(t)) return;
  force_ = wrench.head<3>().norm();
  stamp_ = t;
}

std::string ContactGuard::check(double t) {
  if (!armed()) return "";
  char why[160];
  if (stamp_ < 0.0 || t - stamp_ > max_age_) {
    if (stamp_ < 0.0) {
      std::snprintf(why, sizeof why, "contact guard: no external wrench estimate");
    } else {
      std::snprintf(why, sizeof why, "contact guard: external wrench estimate %.0f ms old (over %.0f)",
                    1000.0 * (t - stamp_), 1000.0 * max_age_);
    }
    return why;
  }
  if (force_ <= limit_) return "";
  if (!tripped_) trip_force_ = force_;
  tripped_ = true;
  std::snprintf(why, sizeof why, "contact: external force %.1f N over %.1f", force_, limit_);
  return why;
}

}  // namespace fruitpack
