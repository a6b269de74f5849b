#include "mapping/safety.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace teleop::mapping {

void ValidateSafetyOptions(const SafetyOptions& o) {
  if (!(o.lost_timeout_s > 0)) throw std::invalid_argument("safety.lost_timeout_s must be > 0");
  if (!(o.stale_timeout_s > 0)) throw std::invalid_argument("safety.stale_timeout_s must be > 0");
  if (!(o.max_dt_s > 0)) throw std::invalid_argument("safety.max_dt_s must be > 0");
  if (!(o.velocity_scale > 0) || o.velocity_scale > 1.0)
    throw std::invalid_argument("safety.velocity_scale must be in (0, 1]");
  if (!(o.default_velocity > 0)) throw std::invalid_argument("safety.default_velocity must be > 0");
  if (!(o.workspace_tolerance_m >= 0))
    throw std::invalid_argument("safety.workspace_tolerance_m must be >= 0");
}

JointLimiter::JointLimiter(const urdf::HandModel& model, const SafetyOptions& options)
    : options_(options) {
  ValidateSafetyOptions(options_);
  const auto& independent = model.independent_joints();
  const int n = static_cast<int>(independent.size());
  velocity_.resize(n);
  lower_.resize(n);
  upper_.resize(n);
  for (int i = 0; i < n; ++i) {
    // Bounds include every mimic follower's position and velocity limit through its rule.
    const urdf::IndependentBounds& b = model.independent_bounds()[static_cast<size_t>(i)];
    const double v = b.velocity_limit > 0 ? b.velocity_limit : options_.default_velocity;
    velocity_[i] = v * options_.velocity_scale;
    lower_[i] = b.lower;
    upper_[i] = b.upper;
  }
}

Eigen::VectorXd JointLimiter::MaxStep(double dt_s) const {
  const double dt = std::clamp(std::isfinite(dt_s) ? dt_s : 0.0, 0.0, options_.max_dt_s);
  return velocity_ * dt;
}

Eigen::VectorXd JointLimiter::Step(const Eigen::VectorXd& current, const Eigen::VectorXd& desired,
                                   double dt_s) const {
  const Eigen::VectorXd max_step = MaxStep(dt_s);
  Eigen::VectorXd out = current;
  for (int i = 0; i < out.size(); ++i) {
    const double want = std::isfinite(desired[i]) ? desired[i] : current[i];
    const double step = std::clamp(want - current[i], -max_step[i], max_step[i]);
    out[i] = std::clamp(current[i] + step, lower_[i], upper_[i]);
  }
  return out;
}

}  // namespace teleop::mapping
