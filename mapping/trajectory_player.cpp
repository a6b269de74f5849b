#include "mapping/trajectory_player.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace teleop::mapping {

void CheckTrajectory(const JointTrajectory& t, int joints) {
  if (t.positions.empty()) throw std::invalid_argument("trajectory: needs at least one point");
  if (t.positions.size() != t.times_s.size())
    throw std::invalid_argument("trajectory: needs one time per point");
  double previous = 0.0;
  for (size_t i = 0; i < t.positions.size(); ++i) {
    const std::string point = "trajectory: point " + std::to_string(i);
    if (t.positions[i].size() != joints)
      throw std::invalid_argument(point + " has " + std::to_string(t.positions[i].size()) +
                                  " positions, the hand " + std::to_string(joints) + " joints");
    if (!t.positions[i].allFinite()) throw std::invalid_argument(point + " is not finite");
    if (!std::isfinite(t.times_s[i]) || !(t.times_s[i] > previous))
      throw std::invalid_argument(point + "'s time must be finite and after the previous one");
    previous = t.times_s[i];
  }
}

TrajectoryPlayer::TrajectoryPlayer(JointTrajectory trajectory, Eigen::VectorXd start)
    : trajectory_(std::move(trajectory)), start_(std::move(start)) {
  CheckTrajectory(trajectory_, static_cast<int>(start_.size()));
  if (!start_.allFinite()) throw std::invalid_argument("trajectory: the start is not finite");
}

Eigen::VectorXd TrajectoryPlayer::Sample(double elapsed_s) const {
  if (!(elapsed_s > 0)) return start_;
  const auto& times = trajectory_.times_s;
  const size_t segment =
      static_cast<size_t>(std::upper_bound(times.begin(), times.end(), elapsed_s) - times.begin());
  if (segment >= times.size()) return trajectory_.positions.back();
  const Eigen::VectorXd& from = segment == 0 ? start_ : trajectory_.positions[segment - 1];
  const double t0 = segment == 0 ? 0.0 : times[segment - 1];
  const double u = (elapsed_s - t0) / (times[segment] - t0);
  const double s = u * u * (3.0 - 2.0 * u);
  return from + s * (trajectory_.positions[segment] - from);
}

double SegmentDuration(const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                       const Eigen::VectorXd& velocity_limits, double min_s) {
  double duration = min_s;
  for (Eigen::Index j = 0; j < from.size(); ++j) {
    const double limit = j < velocity_limits.size() ? velocity_limits[j] : 0.0;
    if (limit > 0) duration = std::max(duration, 1.5 * std::abs(to[j] - from[j]) / limit);
  }
  return duration;
}

}  // namespace teleop::mapping
