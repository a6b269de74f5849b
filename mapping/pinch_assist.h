#pragma once

#include <Eigen/Core>
#include <vector>

#include "mapping/ik.h"
#include "urdf/hand_model.h"

namespace teleop::mapping {

/// The pinch of robot.home "auto": as the operator's two pinch fingertips close, their mapped
/// robot targets are drawn to one point both robot fingertips can reach, so the pinch closes
/// on any hand whose two workspaces meet, however differently k_i and R_RH map the two human
/// motions (a one-joint index follows a curve the mapped thumb target seldom crosses). The
/// pull grows smoothly with the closure (0 at the initialization distance, 1 when the markers
/// are `closed_gap_m` apart); a free motion that does not bring the two tips together is not
/// changed. Not thread-safe.
class PinchAssist {
 public:
  /// `ik`: the mapper's solver options; the fingers' shared joints (a wrist) are kept where
  /// they are while the meeting point is sought. Throws std::invalid_argument for a finger
  /// index out of range, equal fingers or closed_gap_m < 0.
  PinchAssist(const urdf::HandModel& model, int finger_a, int finger_b, IkOptions ik,
              double closed_gap_m);

  /// Closure of the pinch in [0, 1]: 0 while the human tips are `start_apart_m` or more
  /// apart, 1 at `closed_gap_m` or closer, linear between (0 when start <= closed + 5 mm).
  static double Closure(double start_apart_m, double apart_m, double closed_gap_m);

  /// A point near `midpoint_r` (robot palm frame, m) that both fingertips reach from joints
  /// `q` (independent): alternating IK projections onto the two workspaces (warm from the
  /// last call's joints until Forget() or a pinch that opens). Warm, a point whose tips end
  /// more than 2 mm farther apart than the last call's is not taken: the last point is
  /// projected again and kept if it closes better, so the targets never jump to a worse
  /// meeting point in one frame. `gap_m`, when given, receives the distance of the two
  /// reached tips of the last projection: how closely the pinch closes there.
  Eigen::Vector3d MeetingPoint(const Eigen::Vector3d& midpoint_r, const Eigen::VectorXd& q,
                               double* gap_m = nullptr);
  /// The next MeetingPoint starts cold, from the hand's pose.
  void Forget() { warm_.resize(0); }
  /// The joints (independent) the last MeetingPoint ended at: both tips near the point.
  const Eigen::VectorXd& meeting_joints() const { return warm_; }

  /// Moves the mapped targets `target_a_r`, `target_b_r` (robot palm frame, m) toward their
  /// meeting point by the smoothstep of the closure of the human tips (`start_*_h` at the
  /// anchor, `now_*_h` this frame; human palm frame, m), rescaled so that nothing moves up
  /// to a closure of 0.2 (no meeting point is sought there). Returns the closure.
  double Apply(const Eigen::Vector3d& start_a_h, const Eigen::Vector3d& start_b_h,
               const Eigen::Vector3d& now_a_h, const Eigen::Vector3d& now_b_h,
               const Eigen::VectorXd& q, Eigen::Vector3d& target_a_r, Eigen::Vector3d& target_b_r);

  int finger_a() const { return a_; }  ///< model finger index of the first pinch finger
  int finger_b() const { return b_; }  ///< model finger index of the second pinch finger

 private:
  /// Alternating projections of `point` onto the two workspaces from work_ (updated);
  /// `gap_m` gets the reached tips' distance of the last one.
  Eigen::Vector3d Project(Eigen::Vector3d point, int projections, double& gap_m);
  /// Keeps work_ and `point` as the last meeting point; returns `point`.
  Eigen::Vector3d Keep(const Eigen::Vector3d& point, double* gap_m);

  int a_, b_;
  double closed_gap_m_;
  HandIk ik_;
  std::vector<int> shared_;      ///< independent variables not owned by either finger
  Eigen::VectorXd work_, warm_;  ///< meeting-point solve; its last result (empty: none)
  Eigen::Vector3d last_point_ = Eigen::Vector3d::Zero();  ///< the last meeting point
  double last_gap_m_ = 0.0;                               ///< its reached tips' distance
};

}  // namespace teleop::mapping
