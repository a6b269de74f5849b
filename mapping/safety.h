#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "urdf/hand_model.h"

namespace teleop::mapping {

/// Safety options (DESIGN.md §8).
struct SafetyOptions {
  double lost_timeout_s = 0.5;    ///< a finger unseen this long is reported lost (it holds before)
  double stale_timeout_s = 0.1;   ///< no frame this long: the whole hand holds
  double max_dt_s = 0.1;          ///< dt used for the velocity limit is capped at this (s)
  double velocity_scale = 1.0;    ///< fraction of the URDF velocity limits actually allowed
  double default_velocity = 1.0;  ///< rad/s (or m/s) for joints whose URDF gives no velocity
  /// A clamped IK target is flagged out of workspace only when the reached tip is farther
  /// than this from it (m): a straight finger at its reach limit is not flagged for noise.
  double workspace_tolerance_m = 0.002;
};

/// Enforces the URDF position limits and a per-frame step of at most
/// velocity_limit * velocity_scale * dt on the independent joint vector; both include the
/// mimic followers' limits (HandModel::independent_bounds()).
class JointLimiter {
 public:
  /// Throws std::invalid_argument if a timeout or scale is not positive.
  JointLimiter(const urdf::HandModel& model, const SafetyOptions& options);

  /// Moves `current` toward `desired` by at most the allowed step for `dt_s` (capped at
  /// max_dt_s; negative counts as 0) and clamps into the position limits. Returns the result.
  Eigen::VectorXd Step(const Eigen::VectorXd& current, const Eigen::VectorXd& desired,
                       double dt_s) const;
  /// Largest step of each independent joint for `dt_s` (after the cap).
  Eigen::VectorXd MaxStep(double dt_s) const;

  const Eigen::VectorXd& velocity_limits() const { return velocity_; }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const SafetyOptions& options() const { return options_; }

 private:
  SafetyOptions options_;
  Eigen::VectorXd velocity_, lower_, upper_;
};

/// Throws std::invalid_argument naming the bad field of `options`.
void ValidateSafetyOptions(const SafetyOptions& options);

}  // namespace teleop::mapping
