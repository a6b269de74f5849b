#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "urdf/hand_model.h"

namespace teleop::urdf {
namespace {

constexpr double kPositionTolerance = 1e-9;
constexpr double kVelocityTolerance = 1e-6;

/// A joint's position as multiplier * independent[variable] + offset (variable -1: fixed).
struct Rule {
  int variable = -1;
  double multiplier = 1.0;
  double offset = 0.0;
};

/// Composes the mimic rules from joint `j` up to its independent source (cycles were
/// refused when the rules were resolved).
Rule RuleOf(const std::vector<Joint>& joints, int j) {
  Rule rule;
  while (joints[j].mimic) {
    rule.offset += rule.multiplier * joints[j].mimic->offset;
    rule.multiplier *= joints[j].mimic->multiplier;
    j = joints[j].mimic->source;
  }
  rule.variable = joints[j].independent_index;
  return rule;
}

std::string Number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace

void HandModel::ResolveBounds() {
  bounds_.clear();
  for (int j : independent_) {
    const Joint& joint = joints_[j];
    bounds_.push_back({joint.lower, joint.upper, joint.velocity_limit, joint.name, joint.name,
                       joint.velocity_limit > 0 ? joint.name : ""});
  }
  for (const Joint& follower : joints_) {
    if (!follower.mimic) continue;
    const Rule rule = RuleOf(joints_, static_cast<int>(&follower - joints_.data()));
    if (rule.variable < 0) continue;
    IndependentBounds& b = bounds_[static_cast<std::size_t>(rule.variable)];
    const double m = rule.multiplier;
    if (m == 0.0) {
      if (!(rule.offset >= follower.lower && rule.offset <= follower.upper)) {
        throw std::runtime_error("mimic joint '" + follower.name + "' stays at " +
                                 Number(rule.offset) + ", outside its limits");
      }
      continue;
    }
    // follower.lower <= m q + o <= follower.upper, solved for q.
    double low = (follower.lower - rule.offset) / m;
    double high = (follower.upper - rule.offset) / m;
    if (m < 0) std::swap(low, high);
    if (low > b.lower) {
      b.lower = low;
      b.lower_by = follower.name;
    }
    if (high < b.upper) {
      b.upper = high;
      b.upper_by = follower.name;
    }
    if (follower.velocity_limit > 0) {
      const double v = follower.velocity_limit / std::abs(m);
      if (!(b.velocity_limit > 0) || v < b.velocity_limit) {
        b.velocity_limit = v;
        b.velocity_by = follower.name;
      }
    }
  }
  for (std::size_t i = 0; i < bounds_.size(); ++i) {
    const IndependentBounds& b = bounds_[i];
    if (b.lower > b.upper) {
      throw std::runtime_error("joint '" + joints_[independent_[i]].name +
                               "' has no position at which its mimic followers stay in their "
                               "limits ('" +
                               b.lower_by + "' needs >= " + Number(b.lower) + ", '" + b.upper_by +
                               "' <= " + Number(b.upper) + ")");
    }
  }
}

std::string HandModel::LimitProblem(const Eigen::VectorXd& independent) const {
  const Eigen::VectorXd full = FullPositions(independent);
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const Joint& joint = joints_[j];
    if (joint.type == JointType::kFixed) continue;
    const double q = full[static_cast<Eigen::Index>(j)];
    if (q >= joint.lower - kPositionTolerance && q <= joint.upper + kPositionTolerance) continue;
    std::string text = "joint '" + joint.name + "'";
    if (joint.mimic) {
      const Rule rule = RuleOf(joints_, static_cast<int>(j));
      const Joint& leader = joints_[independent_[static_cast<std::size_t>(rule.variable)]];
      text = "mimic joint '" + joint.name + "' (" + Number(rule.multiplier) + " x '" + leader.name +
             "' + " + Number(rule.offset) + ") would be at " + Number(q) + " with '" + leader.name +
             "' = " + Number(independent[static_cast<Eigen::Index>(rule.variable)]);
    } else {
      text += " = " + Number(q);
    }
    return text + ", outside its limits [" + Number(joint.lower) + ", " + Number(joint.upper) + "]";
  }
  return "";
}

int HandModel::CountLimitViolations(const Eigen::VectorXd& independent,
                                    const Eigen::VectorXd& independent_velocity) const {
  const Eigen::VectorXd full = FullPositions(independent);
  const bool velocities = independent_velocity.size() > 0;
  Eigen::VectorXd full_velocity;
  if (velocities) {
    // Velocities follow the rules without offsets: d/dt (m q + o) = m dq/dt.
    if (independent_velocity.size() != static_cast<Eigen::Index>(independent_.size())) {
      throw std::invalid_argument("HandModel::CountLimitViolations: expected " +
                                  std::to_string(independent_.size()) + " velocities, got " +
                                  std::to_string(independent_velocity.size()));
    }
    full_velocity = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(joints_.size()));
    for (std::size_t j = 0; j < joints_.size(); ++j) {
      if (joints_[j].type == JointType::kFixed) continue;
      const Rule rule = RuleOf(joints_, static_cast<int>(j));
      if (rule.variable >= 0) {
        full_velocity[static_cast<Eigen::Index>(j)] =
            rule.multiplier * independent_velocity[rule.variable];
      }
    }
  }
  int count = 0;
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const Joint& joint = joints_[j];
    if (joint.type == JointType::kFixed) continue;
    const auto k = static_cast<Eigen::Index>(j);
    if (!(full[k] >= joint.lower - kPositionTolerance &&
          full[k] <= joint.upper + kPositionTolerance))
      ++count;
    if (velocities && joint.velocity_limit > 0 &&
        !(std::abs(full_velocity[k]) <= joint.velocity_limit * (1.0 + kVelocityTolerance)))
      ++count;
  }
  return count;
}

}  // namespace teleop::urdf
