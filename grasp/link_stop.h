#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <vector>

#include "grasp/hand_collision.h"
#include "grasp/object.h"
#include "urdf/hand_model.h"

namespace teleop::grasp {

/// Options of LinkStop.
struct LinkStopOptions {
  /// Halvings of a stopped step: the kept fraction is within 2^-bisection_steps of the
  /// largest one that keeps the links out. Must be in 1..30.
  int bisection_steps = 10;
};

/// Result of LinkStop::Apply.
struct LinkStopResult {
  Eigen::VectorXd positions;  ///< independent joints after the stop (rad or m)
  /// Per finger (HandModel::fingers() order): the fraction of its step from `from` toward
  /// `to` that was kept, 1 when nothing stopped it.
  std::vector<double> fraction;
  int poses_checked = 0;  ///< collision checks of a pose (the cost)
};

/// Maps a commanded independent pose to the pose the robot will reach for it (the joint
/// limiter's step from the current command), so that the checked pose is the one reached.
using ReachFunction = std::function<Eigen::VectorXd(const Eigen::VectorXd&)>;

/// Stops every link of the hand at contact with the objects: the step after the IK. The
/// independent joints split into groups that move disjoint sets of links (one per finger,
/// unless a joint such as a wrist moves several); per group, the largest step from the
/// previous (non-penetrating) pose toward the IK's solution, on the straight joint-space
/// segment, that keeps every link it moves at most margin_m deep in any object (FCL
/// collision queries, bisection). A group already deeper than the margin at `from` may move
/// where it gets no deeper. Links no joint moves (the palm) are not checked. Immutable;
/// thread-safe for Apply.
class LinkStop {
 public:
  /// Throws std::invalid_argument for a null hand, a bad object (CheckObject), a negative
  /// margin or bisection_steps out of range.
  LinkStop(const urdf::HandModel& model, std::shared_ptr<const HandCollision> hand,
           std::vector<Object> objects, double margin_m, LinkStopOptions options = {});

  /// The pose to command instead of `to`, from the command in force `from` (independent
  /// joints). `reach` (empty: identity) gives the pose reached for a command; each group's
  /// check is made there. Without objects `to` comes back unchanged, nothing checked.
  LinkStopResult Apply(const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                       const ReachFunction& reach = {}) const;

  /// Per independent joint: the group it belongs to (joints that move a common link share one).
  const std::vector<int>& group_of_variable() const { return group_of_variable_; }

 private:
  /// Deepest penetration (m) of the links of `group` at the commanded pose `q`.
  double GroupDepth(int group, const Eigen::VectorXd& q, const ReachFunction& reach) const;

  urdf::HandModel model_;
  ContactFinder finder_;
  double margin_m_;
  LinkStopOptions options_;
  std::vector<int> group_of_variable_;
  std::vector<std::vector<char>> group_links_;  ///< per group: which links it moves
};

}  // namespace teleop::grasp
