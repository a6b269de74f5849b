#pragma once

#include <Eigen/Core>
#include <vector>

#include "mapping/ik_chain.h"
#include "urdf/hand_model.h"

namespace teleop::mapping {

/// Options of the per-finger damped least squares solver. HandIk's constructor throws
/// std::invalid_argument for an impossible value (non-positive tolerance, damping, step
/// or iteration count, negative stall, residual_damping, seed_samples or restart_skip_m, restarts outside [0, 64]).
struct IkOptions {
  int max_iterations = 100;       ///< per finger per solve (and per restart)
  double tolerance_m = 1e-5;      ///< stop when the tip is this close to the target
  double damping = 1e-3;          ///< DLS damping lambda (m)
  /// Extra damping per metre of tip error: lambda^2 = damping^2 + (residual_damping * error)^2,
  /// so out-of-reach targets descend robustly toward the nearest reachable point.
  double residual_damping = 0.2;
  double max_step_rad = 0.2;      ///< largest joint change in one iteration
  double stall_m = 1e-9;          ///< stop when one iteration improves less than this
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

/// Inverse kinematics for every finger of a hand: fingertip targets in the palm
/// frame -> independent joint positions, within limits, mimic rules respected.
/// Damped least squares on the analytic positional Jacobian; a joint at a limit whose
/// step points outward is dropped for that iteration so the others keep moving; every
/// iterate is clamped and only steps that reduce the distance are taken (halving).
/// Only independent-joint limits are enforced (mimic joints follow their rule, like
/// HandModel::Clamp). A target with a NaN/inf coordinate keeps the finger's joints
/// (non-finite entries replaced by home, all clamped) and reports kClamped with
/// error_m = +inf. Out-of-reach targets restart from sampled seeds (see IkOptions); the
/// solver remembers per finger its last clamped output so a finger that stays out of reach
/// is not restarted every frame. Not thread-safe, one solver per thread.
class HandIk {
 public:
  explicit HandIk(const urdf::HandModel& model, IkOptions options = {});

  /// Solves finger `finger` for `target_in_palm` (m), starting from and writing into
  /// `independent` (only this finger's variables change). Never NaN, never outside limits.
  /// Throws std::invalid_argument for a finger out of range or a wrong vector size.
  FingerIkResult SolveFinger(int finger, const Eigen::Vector3d& target_in_palm,
                             Eigen::VectorXd& independent);

  /// Solves all fingers; targets indexed like model.fingers(). Warm-starts from `independent`.
  /// Fingers are solved in model order; a variable shared by several fingers is moved only
  /// by the first finger listing it and held by the later ones, so every result describes
  /// the returned vector. Throws std::invalid_argument for wrong sizes.
  std::vector<FingerIkResult> SolveHand(const std::vector<Eigen::Vector3d>& targets_in_palm,
                                        Eigen::VectorXd& independent);
  /// As above, writing into `results` (resized to the finger count): no allocation once sized.
  void SolveHand(const std::vector<Eigen::Vector3d>& targets_in_palm, Eigen::VectorXd& independent,
                 std::vector<FingerIkResult>& results);

  const urdf::HandModel& model() const { return model_; }
  const IkOptions& options() const { return options_; }
  /// The compact chain of finger `finger` (its variables and limits); index must be valid.
  const FingerChain& chain(int finger) const { return chains_.at(static_cast<size_t>(finger)); }

 private:
  /// One damped least squares descent from `q`; returns the iterations used.
  int Descend(const FingerChain& chain, const Eigen::Vector3d& target, unsigned free_mask,
              FingerVector& q, Eigen::Vector3d& tip, double& error) const;
  /// Descents from the samples nearest the target; keeps the best in `best`.
  void Restart(int finger, const Eigen::Vector3d& target, unsigned free_mask,
               const FingerVector& start, FingerVector& best, double& best_error,
               FingerIkResult& result) const;
  FingerIkResult Solve(int finger, const Eigen::Vector3d& target, unsigned free_mask,
                       Eigen::VectorXd& independent);
  void CheckSize(const Eigen::VectorXd& independent) const;

  urdf::HandModel model_;
  IkOptions options_;
  std::vector<FingerChain> chains_;
  std::vector<unsigned> owned_mask_;              ///< per finger: variables SolveHand moves
  /// Per finger: sampled configurations and their tips (palm frame, m), restart seeds.
  std::vector<std::vector<FingerVector>> sample_q_;
  std::vector<std::vector<Eigen::Vector3d>> sample_tip_;
  /// Per finger, for restart_skip_m: the last clamped output and last restarted target.
  struct ClampMemory {
    bool clamped = false;
    FingerVector output;
    Eigen::Vector3d restart_target = Eigen::Vector3d::Zero();
  };
  std::vector<ClampMemory> memory_;
};

}  // namespace teleop::mapping
