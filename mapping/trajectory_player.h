#pragma once

#include <Eigen/Core>
#include <vector>

namespace teleop::mapping {

/// Waypoints of the independent joints (a trajectory_msgs/JointTrajectory without names):
/// positions[i] is to be reached at times_s[i] after the start, strictly increasing, > 0.
struct JointTrajectory {
  std::vector<Eigen::VectorXd> positions;  ///< independent joints, rad or m
  std::vector<double> times_s;             ///< time from start of each point (s)
};

/// Throws std::invalid_argument unless `trajectory` has >= 1 point, one time per point,
/// times finite, > 0 and strictly increasing, every point of size `joints` and finite.
void CheckTrajectory(const JointTrajectory& trajectory, int joints);

/// Plays a JointTrajectory from a start pose: each segment (start -> point 0 -> point 1 ...)
/// is a smooth step 3u^2 - 2u^3 (zero velocity at every point), so the peak velocity of a
/// joint on a segment is 1.5 * its change / the segment's duration.
class TrajectoryPlayer {
 public:
  /// Throws std::invalid_argument as CheckTrajectory, or if `start` has another size.
  TrajectoryPlayer(JointTrajectory trajectory, Eigen::VectorXd start);

  /// The pose `elapsed_s` after the start (the start before 0, the last point after the end).
  Eigen::VectorXd Sample(double elapsed_s) const;
  /// Whether `elapsed_s` is at or past the last point's time.
  bool Done(double elapsed_s) const { return elapsed_s >= trajectory_.times_s.back(); }
  double duration_s() const { return trajectory_.times_s.back(); }
  const Eigen::VectorXd& last() const { return trajectory_.positions.back(); }

 private:
  JointTrajectory trajectory_;
  Eigen::VectorXd start_;
};

/// The time a smooth step (as TrajectoryPlayer plays it) needs to move from `from` to `to`
/// with no joint faster than `velocity_limits` (rad/s or m/s, > 0): 1.5 * max |change| / limit,
/// at least `min_s`.
double SegmentDuration(const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                       const Eigen::VectorXd& velocity_limits, double min_s);

}  // namespace teleop::mapping
