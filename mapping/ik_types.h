#pragma once

#include <Eigen/Core>
#include <vector>

namespace teleop::mapping {

/// Most sampled restarts a solve may make (IkOptions::restarts).
inline constexpr int kMaxIkRestarts = 64;

/// Options of the per-finger damped least squares solver. HandIk's constructor throws
/// std::invalid_argument for an impossible value (non-positive tolerance, damping, step
/// or iteration count, negative stall, residual_damping, seed_samples or restart_skip_m, restarts
/// outside [0, 64]).
struct IkOptions {
  int max_iterations = 100;   ///< per finger per solve (and per restart)
  double tolerance_m = 1e-5;  ///< stop when the tip is this close to the target
  double damping = 1e-3;      ///< DLS damping lambda (m)
  /// Extra damping per metre of tip error: lambda^2 = damping^2 + (residual_damping * error)^2,
  /// so out-of-reach targets descend robustly toward the nearest reachable point.
  double residual_damping = 0.2;
  double max_step_rad = 0.2;  ///< largest joint change in one iteration
  double stall_m = 1e-9;      ///< stop when one iteration improves less than this
  /// When a solve ends farther than tolerance_m, this many extra solves start from the
  /// sampled configurations (below) whose tips are nearest the target; the best is kept
  /// if it beats the first result by more than tolerance_m (or converges). 0: none.
  int restarts = 6;
  /// Configurations per finger sampled over the joint limits at construction (Halton
  /// sequence plus mid-range), with their tips: the restart seeds.
  int seed_samples = 1024;
  /// Restarts are skipped while a finger stays out of reach: when its previous solve ended
  /// clamped, it starts from that solve's output and the target moved less than this (m)
  /// since the last restarted solve. 0: always restart.
  double restart_skip_m = 0.005;
  /// Independent-vector indices the solver never moves (robot.locked_joints): they keep
  /// the value they have in the vector passed in. Out of range: std::invalid_argument.
  std::vector<int> locked_variables;
};

/// How a finger's solve ended. Expected outcomes are values, never exceptions.
enum class IkStatus {
  kConverged,  ///< tip within tolerance of the target
  kClamped,    ///< target out of reach (or not finite): tip at the nearest reachable point found
};

/// Result for one finger.
struct FingerIkResult {
  IkStatus status = IkStatus::kConverged;
  Eigen::Vector3d tip_in_palm = Eigen::Vector3d::Zero();  ///< reached tip position, m
  double error_m = 0.0;  ///< distance from reached tip to the target, m (+inf: target not finite)
  int iterations = 0;    ///< DLS iterations, restarts included
};

}  // namespace teleop::mapping
