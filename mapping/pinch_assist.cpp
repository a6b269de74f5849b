#include "mapping/pinch_assist.h"

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace teleop::mapping {
namespace {

// Alternating projections per meeting point: few when starting from the last one, more
// from the hand's pose (the first frame of a pinch, or `hand check`).
constexpr int kWarmProjections = 6, kColdProjections = 40;
constexpr double kMinTravelM = 0.005;  // a pinch that starts closed has nothing to assist
// Below this closure nothing is pulled (and no meeting point sought): a press or a free
// motion that brings the two tips a little closer stays the plain mapping.
constexpr double kPullFrom = 0.2;
constexpr int kMeetingIterations = 30;  // per projection: the solves start warm
// A warm meeting point whose tips end this much farther apart than the last one's is a
// slide to another, worse meeting point, not the pinch moving.
constexpr double kWorseGapM = 0.002;

/// The solver options with the two fingers' shared (not owned) variables locked.
IkOptions MeetingOptions(const urdf::HandModel& model, int a, int b, IkOptions options) {
  const int fingers = static_cast<int>(model.fingers().size());
  if (a < 0 || b < 0 || a >= fingers || b >= fingers || a == b)
    throw std::invalid_argument("pinch assist: two different fingers of the hand are needed");
  for (int f : {a, b}) {
    const std::vector<int> owned = model.OwnedVariables(f);
    for (int v : model.fingers()[static_cast<size_t>(f)].variables) {
      if (!std::binary_search(owned.begin(), owned.end(), v)) options.locked_variables.push_back(v);
    }
  }
  // Warm, short descents: each projection starts where the last one (or frame) ended.
  options.restarts = 0;
  options.seed_samples = 0;
  options.max_iterations = std::min(options.max_iterations, kMeetingIterations);
  return options;
}

}  // namespace

PinchAssist::PinchAssist(const urdf::HandModel& model, int finger_a, int finger_b, IkOptions ik,
                         double closed_gap_m)
    : a_(finger_a),
      b_(finger_b),
      closed_gap_m_(closed_gap_m),
      ik_(model, MeetingOptions(model, finger_a, finger_b, std::move(ik))) {
  if (!(closed_gap_m >= 0)) throw std::invalid_argument("pinch assist: closed_gap_m must be >= 0");
  // Every variable that is not one of the two fingers' own (free) joints.
  std::vector<bool> own(model.independent_joints().size(), false);
  for (int f : {a_, b_})
    for (int v : model.OwnedVariables(f)) own[static_cast<size_t>(v)] = true;
  for (size_t v = 0; v < own.size(); ++v)
    if (!own[v]) shared_.push_back(static_cast<int>(v));
}

double PinchAssist::Closure(double start_apart_m, double apart_m, double closed_gap_m) {
  const double travel = start_apart_m - closed_gap_m;
  if (!(travel > kMinTravelM)) return 0.0;
  return std::clamp((start_apart_m - apart_m) / travel, 0.0, 1.0);
}

Eigen::Vector3d PinchAssist::Project(Eigen::Vector3d point, int projections, double& gap_m) {
  for (int i = 0; i < projections; ++i) {
    const Eigen::Vector3d on_b = ik_.SolveFinger(b_, point, work_).tip_in_palm;
    const Eigen::Vector3d on_a = ik_.SolveFinger(a_, on_b, work_).tip_in_palm;
    point = 0.5 * (on_a + on_b);
    gap_m = (on_a - on_b).norm();
  }
  return point;
}

Eigen::Vector3d PinchAssist::MeetingPoint(const Eigen::Vector3d& midpoint_r,
                                          const Eigen::VectorXd& q, double* gap_m) {
  // Each finger's own joints start where the last meeting point left them (warm from frame
  // to frame); everything else, shared joints included, where the hand is now.
  const bool warm = warm_.size() == q.size();
  if (!warm) {
    work_ = q;
    const Eigen::Vector3d point = Project(midpoint_r, kColdProjections, last_gap_m_);
    return Keep(point, gap_m);
  }
  for (int v : shared_) warm_[v] = q[v];
  work_ = warm_;
  double gap = 0.0;
  const Eigen::Vector3d point = Project(midpoint_r, kWarmProjections, gap);
  if (gap <= last_gap_m_ + kWorseGapM) {
    last_gap_m_ = gap;
    return Keep(point, gap_m);
  }
  // The projections from the moved midpoint slid to another meeting point far worse than the
  // last (a finger stopped at a joint limit away from the other): the targets would jump
  // there in one frame and the pinch open. Stay with the last one, projected again.
  const Eigen::VectorXd slid = work_;
  work_ = warm_;
  double kept_gap = 0.0;
  const Eigen::Vector3d kept = Project(last_point_, kWarmProjections, kept_gap);
  if (kept_gap < gap) {
    last_gap_m_ = kept_gap;
    return Keep(kept, gap_m);
  }
  work_ = slid;
  last_gap_m_ = gap;
  return Keep(point, gap_m);
}

Eigen::Vector3d PinchAssist::Keep(const Eigen::Vector3d& point, double* gap_m) {
  warm_ = work_;
  last_point_ = point;
  if (gap_m) *gap_m = last_gap_m_;
  return point;
}

double PinchAssist::Apply(const Eigen::Vector3d& start_a_h, const Eigen::Vector3d& start_b_h,
                          const Eigen::Vector3d& now_a_h, const Eigen::Vector3d& now_b_h,
                          const Eigen::VectorXd& q, Eigen::Vector3d& target_a_r,
                          Eigen::Vector3d& target_b_r) {
  const double closure =
      Closure((start_a_h - start_b_h).norm(), (now_a_h - now_b_h).norm(), closed_gap_m_);
  if (closure <= kPullFrom) {
    Forget();  // the next pinch starts from the hand's pose
    return closure;
  }
  const double u = (closure - kPullFrom) / (1.0 - kPullFrom);
  const double pull = u * u * (3.0 - 2.0 * u);
  const Eigen::Vector3d meet = MeetingPoint(0.5 * (target_a_r + target_b_r), q);
  target_a_r += pull * (meet - target_a_r);
  target_b_r += pull * (meet - target_b_r);
  return closure;
}

}  // namespace teleop::mapping
