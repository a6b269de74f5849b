#include "mapping/pinch_assist.h"

#include <algorithm>
#include <stdexcept>

namespace teleop::mapping {
namespace {

constexpr int kProjections = 12;       // alternating projections per meeting point
constexpr double kMinTravelM = 0.005;  // a pinch that starts closed has nothing to assist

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
}

double PinchAssist::Closure(double start_apart_m, double apart_m, double closed_gap_m) {
  const double travel = start_apart_m - closed_gap_m;
  if (!(travel > kMinTravelM)) return 0.0;
  return std::clamp((start_apart_m - apart_m) / travel, 0.0, 1.0);
}

Eigen::Vector3d PinchAssist::MeetingPoint(const Eigen::Vector3d& midpoint_r,
                                          const Eigen::VectorXd& q) {
  Eigen::Vector3d point = midpoint_r;
  work_ = q;
  for (int i = 0; i < kProjections; ++i) {
    const Eigen::Vector3d on_b = ik_.SolveFinger(b_, point, work_).tip_in_palm;
    const Eigen::Vector3d on_a = ik_.SolveFinger(a_, on_b, work_).tip_in_palm;
    point = 0.5 * (on_a + on_b);
  }
  return point;
}

double PinchAssist::Apply(const Eigen::Vector3d& start_a_h, const Eigen::Vector3d& start_b_h,
                          const Eigen::Vector3d& now_a_h, const Eigen::Vector3d& now_b_h,
                          const Eigen::VectorXd& q, Eigen::Vector3d& target_a_r,
                          Eigen::Vector3d& target_b_r) {
  const double closure =
      Closure((start_a_h - start_b_h).norm(), (now_a_h - now_b_h).norm(), closed_gap_m_);
  if (closure <= 0.0) return 0.0;
  const double pull = closure * closure * (3.0 - 2.0 * closure);
  const Eigen::Vector3d meet = MeetingPoint(0.5 * (target_a_r + target_b_r), q);
  target_a_r += pull * (meet - target_a_r);
  target_b_r += pull * (meet - target_b_r);
  return closure;
}

}  // namespace teleop::mapping
