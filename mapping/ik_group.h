#pragma once

#include <Eigen/Core>
#include <vector>

#include "mapping/ik_chain.h"
#include "mapping/ik_types.h"

namespace teleop::mapping {

/// Fingers whose chains share a variable (a wrist), solved together: every member's
/// fingertip task is one block of a single damped least squares problem over the union of
/// their free variables, so a shared joint serves all of them at once instead of the first
/// finger alone. Same damped least squares step (ik_step.h), step cap, halving and stall
/// rules as HandIk's per-finger descent; one descent from the given start (HandIk restarts
/// it from sampled seeds). Not thread-safe; reusable (its workspace is kept).
class FingerGroupIk {
 public:
  /// `members`: finger indices into `chains`; `free_variables`: independent-vector indices the
  /// solve may move (locked joints excluded), ascending. Bounds come from the chains.
  FingerGroupIk(const std::vector<FingerChain>& chains, std::vector<int> members,
                std::vector<int> free_variables);

  /// Solves every member for its target (`targets_in_palm` indexed like `chains`), starting
  /// from and writing into `independent`; writes each member's result into `results`. A
  /// member with a non-finite target holds its current tip and reports kClamped, error +inf.
  /// `chains` must be the chains the group was built from.
  void Solve(const std::vector<FingerChain>& chains,
             const std::vector<Eigen::Vector3d>& targets_in_palm, const IkOptions& options,
             Eigen::VectorXd& independent, std::vector<FingerIkResult>& results);

  const std::vector<int>& members() const { return members_; }

 private:
  /// Tips, stacked residual and (if `jacobian`) the stacked Jacobian at union positions `x`.
  double Evaluate(const std::vector<FingerChain>& chains, const Eigen::VectorXd& x,
                  const Eigen::VectorXd& independent, Eigen::MatrixXd* jacobian,
                  Eigen::VectorXd& residual, std::vector<Eigen::Vector3d>& tips) const;

  std::vector<int> members_;
  std::vector<int> variables_;            ///< union free variables, independent indices
  std::vector<std::vector<int>> column_;  ///< per member, per local variable: union column or -1
  Eigen::VectorXd lower_, upper_;         ///< bounds of the union variables
  std::vector<Eigen::Vector3d> targets_;  ///< this solve's member targets
};

}  // namespace teleop::mapping
