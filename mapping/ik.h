#pragma once

#include <Eigen/Core>
#include <vector>

#include "urdf/hand_model.h"

namespace teleop::mapping {

/// Options of the per-finger damped least squares solver.
struct IkOptions {
  int max_iterations = 100;       ///< per finger per solve
  double tolerance_m = 1e-5;      ///< stop when the tip is this close to the target
  double damping = 1e-3;          ///< DLS damping lambda (m)
  double max_step_rad = 0.2;      ///< largest joint change in one iteration
  double stall_m = 1e-9;          ///< stop when one iteration improves less than this
};

/// How a finger's solve ended. Expected outcomes are values, never exceptions.
enum class IkStatus {
  kConverged,  ///< tip within tolerance of the target
  kClamped,    ///< target out of reach: tip at the nearest reachable point found
};

/// Result for one finger.
struct FingerIkResult {
  IkStatus status = IkStatus::kConverged;
  Eigen::Vector3d tip_in_palm = Eigen::Vector3d::Zero();  ///< reached tip position, m
  double error_m = 0.0;  ///< distance from reached tip to the target, m
  int iterations = 0;
};

/// Inverse kinematics for every finger of a hand: fingertip targets in the palm
/// frame -> independent joint positions, within limits, mimic rules respected.
/// Holds a reusable workspace; not thread-safe, one solver per thread.
class HandIk {
 public:
  explicit HandIk(const urdf::HandModel& model, IkOptions options = {});

  /// Solves finger `finger` for `target_in_palm` (m), starting from and writing into
  /// `independent` (only this finger's variables change). Never NaN, never outside limits.
  FingerIkResult SolveFinger(int finger, const Eigen::Vector3d& target_in_palm,
                             Eigen::VectorXd& independent);

  /// Solves all fingers; targets indexed like model.fingers(). Warm-starts from `independent`.
  std::vector<FingerIkResult> SolveHand(const std::vector<Eigen::Vector3d>& targets_in_palm,
                                        Eigen::VectorXd& independent);

  const urdf::HandModel& model() const { return model_; }
  const IkOptions& options() const { return options_; }

 private:
  urdf::HandModel model_;
  IkOptions options_;
};

}  // namespace teleop::mapping
