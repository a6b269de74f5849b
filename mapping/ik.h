#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "mapping/ik_chain.h"
#include "mapping/ik_group.h"
#include "mapping/ik_types.h"
#include "urdf/hand_model.h"

namespace teleop::mapping {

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
  /// `independent` (only this finger's unlocked variables change, shared ones included).
  /// Never NaN, never outside limits.
  /// Throws std::invalid_argument for a finger out of range or a wrong vector size.
  FingerIkResult SolveFinger(int finger, const Eigen::Vector3d& target_in_palm,
                             Eigen::VectorXd& independent);

  /// Solves all fingers; targets indexed like model.fingers(). Warm-starts from `independent`.
  /// Fingers that share no free variable are solved one by one (per-finger descent with
  /// restarts); fingers whose chains share a free variable (a wrist) form a group solved in
  /// one damped least squares step over all their tasks (FingerGroupIk), so a shared joint
  /// is never moved for one finger alone. Every result describes the returned vector.
  /// Throws std::invalid_argument for wrong sizes.
  std::vector<FingerIkResult> SolveHand(const std::vector<Eigen::Vector3d>& targets_in_palm,
                                        Eigen::VectorXd& independent);
  /// As above, writing into `results` (resized to the finger count): no allocation once sized.
  void SolveHand(const std::vector<Eigen::Vector3d>& targets_in_palm, Eigen::VectorXd& independent,
                 std::vector<FingerIkResult>& results);

  const urdf::HandModel& model() const { return model_; }
  const IkOptions& options() const { return options_; }
  /// True when some free variable lies on several fingers' chains (SolveHand groups them).
  bool has_shared_joints() const { return !groups_.empty(); }
  /// The compact chain of finger `finger` (its variables and limits); index must be valid.
  const FingerChain& chain(int finger) const { return chains_.at(static_cast<size_t>(finger)); }

 private:
  /// One damped least squares descent from `q`; returns the iterations used.
  int Descend(const FingerChain& chain, const Eigen::Vector3d& target, unsigned free_mask,
              FingerVector& q, Eigen::Vector3d& tip, double& error) const;
  /// Indices of the `options_.restarts` samples of `finger` whose tips are nearest `target`,
  /// nearest first, into `nearest`; returns how many.
  int NearestSamples(int finger, const Eigen::Vector3d& target,
                     std::array<int, kMaxIkRestarts>& nearest) const;
  /// Solves group `group`; when a member ends unconverged, re-solves from starts whose
  /// fingers' own variables come from their samples nearest their targets (the shared ones
  /// kept, or at home on every second restart) and keeps the smallest summed error.
  void SolveGroup(size_t group, const std::vector<Eigen::Vector3d>& targets,
                  Eigen::VectorXd& independent, std::vector<FingerIkResult>& results);
  /// Descents from the samples nearest the target; keeps the best in `best`.
  void Restart(int finger, const Eigen::Vector3d& target, unsigned free_mask,
               const FingerVector& start, FingerVector& best, double& best_error,
               FingerIkResult& result) const;
  FingerIkResult Solve(int finger, const Eigen::Vector3d& target, unsigned free_mask,
                       Eigen::VectorXd& independent);
  void CheckSize(const Eigen::VectorXd& independent) const;
  /// Builds groups_ and group_of_ from the chains and the locked variables.
  void GroupSharedFingers(const std::vector<bool>& locked);

  urdf::HandModel model_;
  IkOptions options_;
  std::vector<FingerChain> chains_;
  std::vector<unsigned> owned_mask_;  ///< per finger: free (unlocked) local variables
  std::vector<int> group_of_;         ///< per finger: index into groups_, -1 if solved alone
  std::vector<FingerGroupIk> groups_;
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
  std::vector<unsigned> alone_mask_;  ///< per finger: free local variables on no other chain
  /// Per group, for restart_skip_m: whether the last solve ended unconverged, its output and
  /// the targets of the last restarted solve.
  struct GroupMemory {
    bool clamped = false;
    Eigen::VectorXd output;
    std::vector<Eigen::Vector3d> restart_targets;
  };
  std::vector<GroupMemory> group_memory_;
  Eigen::VectorXd group_start_, group_trial_;  ///< SolveGroup's workspaces
  std::vector<FingerIkResult> group_results_;
};

}  // namespace teleop::mapping
